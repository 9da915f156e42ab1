// The ECC fits (ecc.h): the iteration cv::findTransformECC runs, in one pass over the pixels per
// iteration, for the translation, the similarity, the camera turn and the homography.
#include "ecc.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "../core/parallel.h"

namespace probe::detail {

// x0 = 2^l x + (2^l - 1) / 2.
Homography levelToFull(int level) {
  const double s = std::ldexp(1.0, level), o = (s - 1) / 2;
  return {{s, 0, o, 0, s, o, 0, 0, 1}};
}
Homography atLevel(const Homography& full, int level) {
  return levelToFull(level).inverse() * full * levelToFull(level);
}
Homography atFull(const Homography& h, int level) {
  return levelToFull(level) * h * levelToFull(level).inverse();
}

GradientPyramid gradientPyramid(const CodeImage& image, double sigma, int levels) {
  const int channels = image.channels;
  const double toByte = 255.0 / image.maxCode();
  const float offset = static_cast<float>(std::max(1.0, 3.0 * sigma));
  const uint16_t top = image.maxCode();
  cv::Mat logGrey(image.height, image.width, CV_32F), clipped(image.height, image.width, CV_8U);
  visitCodes(image, [&](const auto* codes) {
    for (int y = 0; y < image.height; ++y) {
      auto* row = logGrey.ptr<float>(y);
      auto* clip = clipped.ptr<std::uint8_t>(y);
      for (int x = 0; x < image.width; ++x) {
        const auto* p = codes + (static_cast<std::size_t>(y) * image.width + x) * channels;
        const double v = channels >= 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
        row[x] = std::log(static_cast<float>(v * toByte) + offset);
        clip[x] = *std::max_element(p, p + std::min(channels, 3)) >= top ? 255 : 0;
      }
    }
  });
  // Grown by the reach of the Sobel kernel and a margin for the bilinear sampling of the mask.
  cv::dilate(clipped, clipped, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
  GradientPyramid pyramid;
  cv::Mat level = logGrey, mask = clipped;
  for (int l = 0; l < levels; ++l) {
    if (l > 0) {
      cv::pyrDown(level, level);
      cv::resize(mask, mask, level.size(), 0, 0, cv::INTER_AREA);
    }
    cv::Mat gx, gy, magnitude;
    cv::Sobel(level, gx, CV_32F, 1, 0);
    cv::Sobel(level, gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, magnitude);
    pyramid.magnitude.push_back(magnitude);
    cv::Sobel(magnitude, gx, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(magnitude, gy, CV_32F, 0, 1, 1, 0.5);
    pyramid.gradX.push_back(gx);
    pyramid.gradY.push_back(gy);
    pyramid.unclipped.push_back(mask == 0);
  }
  return pyramid;
}

namespace {

// ECC (Evangelidis and Psarakis's enhanced correlation coefficient, forward additive, the
// iteration cv::findTransformECC runs) for the three models, in one pass over the template per
// iteration: each pixel's warped position, its bilinear samples of frame b's value and gradient,
// and its row of the Jacobian are used once and summed into the Hessian and the projections, as
// the zero-mean images are linear in the sums (OpenCV builds a warped image per gradient, one
// image per parameter and a dot product per Hessian entry: about 4 ms an iteration of a
// homography on 384 x 256 on both cores, against about 1 ms here on one). No pre-filter:
// findTransformECC's default 5 x 5 blur doubled the registration error on the simulated brackets
// (0.13 -> 0.24 px RMS mean on align_bench's cases), as it smears the clipping masks' edges into
// the fit.
//
// The parameters are increments on the entries of the transform in centred coordinates scaled
// to about [-1, 1] (xn = (x - c) / s), which keeps the Hessian well conditioned:
//   translation: tx, ty;  similarity: (1 + a, -b, tx; b, 1 + a, ty), p = (a, b, tx, ty), a
//   rotation, uniform scale and shift (OpenCV's motion types lack it);  homography: h0 .. h7.
// A simpler model's parameters are added to the transform it starts from, so a similarity
// started from a translation stays a similarity.

template <int K>
struct EccSums {
  double n = 0, t = 0, tt = 0, i = 0, ii = 0, ti = 0;
  cv::Matx<double, K, K> hessian = cv::Matx<double, K, K>::zeros();  // upper triangle
  cv::Vec<double, K> g, gt, gi;  // sums of the Jacobian row, times T, times I
};

template <MotionModel M>
constexpr int kParameters = M == MotionModel::Translation  ? 2
                            : M == MotionModel::Similarity ? 4
                                                           : 8;
// The rotation model's parameters: increments of the rotation (3, about the axes), ln zoom, ln f.
constexpr int kRotationParameters = 5;

// a . b0 .. a . b3 over n values, as four independent running sums (one would wait on its own
// additions), vectorised: the order of the additions within each sum is the vector lanes'. Not
// inlined: clang vectorises the loop on its own, not inside the pass's lambda.
__attribute__((noinline)) void fourDots(int n, const double* __restrict a,
                                        const double* __restrict b0, const double* __restrict b1,
                                        const double* __restrict b2, const double* __restrict b3,
                                        std::array<double, 4>& total) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
#pragma omp simd reduction(+ : s0, s1, s2, s3)
  for (int m = 0; m < n; ++m) {
    const double v = a[m];
    s0 += v * b0[m];
    s1 += v * b1[m];
    s2 += v * b2[m];
    s3 += v * b3[m];
  }
  total = {s0, s1, s2, s3};
}

// One pass: the sums over the template's pixels whose warped position lands inside frame b on a
// usable pixel. h: the transform in scaled coordinates (h[8] = 1).
template <MotionModel M>
EccSums<kParameters<M>> eccPass(const cv::Mat& templ, const std::vector<EccSample>& image, int cols,
                                int rows, const double (&h)[9], double cx, double cy, double s,
                                int threads) {
  constexpr int K = kParameters<M>;
  const double inv = 1 / s;
  // Rows in a fixed number of contiguous chunks, summed in chunk order: the sums do not depend
  // on how many threads ran them.
  constexpr int kChunks = 8;
  std::array<EccSums<K>, kChunks> parts;
  detail::parallelFor(kChunks, threads, [&](int chunk) {
    EccSums<K>& sums = parts[chunk];
    const int yBegin = templ.rows * chunk / kChunks, yEnd = templ.rows * (chunk + 1) / kChunks;
    // Per row: the pixels that count gathered first (their Jacobian rows, T and I, one array
    // each), then every sum over them as a loop of its own, which the compiler vectorises (the
    // sums' order within a row is the vector lanes'; rows and chunks add in a fixed order, so
    // the sums still do not depend on the thread count). Summed pixel by pixel into one struct,
    // the 66 running sums lived in memory: a load and a store each per pixel.
    thread_local std::vector<double> buffer;
    buffer.resize(static_cast<std::size_t>(K + 2) * templ.cols);
    double* const jac = buffer.data();  // jac[k * cols + n]
    double* const tvs = jac + static_cast<std::size_t>(K) * templ.cols;
    double* const ivs = tvs + templ.cols;
    const std::size_t stride = static_cast<std::size_t>(templ.cols);
    for (int y = yBegin; y < yEnd; ++y) {
      const float* trow = templ.ptr<float>(y);
      const double yn = (y - cy) * inv;
      int n = 0;
      for (int x = 0; x < templ.cols; ++x) {
        const double xn = (x - cx) * inv;
        double d = 1, un, vn;
        if constexpr (M == MotionModel::Homography) {
          d = 1 / (h[6] * xn + h[7] * yn + 1);
          un = (h[0] * xn + h[1] * yn + h[2]) * d;
          vn = (h[3] * xn + h[4] * yn + h[5]) * d;
        } else {
          un = h[0] * xn + h[1] * yn + h[2];
          vn = h[3] * xn + h[4] * yn + h[5];
        }
        const double u = cx + s * un, v = cy + s * vn;
        if (!(u >= 0 && v >= 0 && u <= cols - 1 && v <= rows - 1)) continue;
        // The mask by its nearest pixel (as ECC warps it), the rest bilinearly.
        const int nu = static_cast<int>(u + 0.5), nv = static_cast<int>(v + 0.5);
        if (image[static_cast<std::size_t>(nv) * cols + nu].usable == 0) continue;
        const int x0 = std::min(static_cast<int>(u), cols - 2),
                  y0 = std::min(static_cast<int>(v), rows - 2);
        const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
        const EccSample* p = &image[static_cast<std::size_t>(y0) * cols + x0];
        const EccSample &p00 = p[0], &p01 = p[1], &p10 = p[cols], &p11 = p[cols + 1];
        const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy,
                    w11 = fx * fy;
        const double iv = w00 * p00.value + w01 * p01.value + w10 * p10.value + w11 * p11.value;
        const double gx = (w00 * p00.gx + w01 * p01.gx + w10 * p10.gx + w11 * p11.gx) * s * d;
        const double gy = (w00 * p00.gy + w01 * p01.gy + w10 * p10.gy + w11 * p11.gy) * s * d;
        double* j = jac + n;  // j[k * stride]: parameter k of this pixel
        if constexpr (M == MotionModel::Translation) {
          j[0] = gx, j[stride] = gy;
        } else if constexpr (M == MotionModel::Similarity) {
          j[0] = gx * xn + gy * yn, j[stride] = gy * xn - gx * yn, j[2 * stride] = gx,
          j[3 * stride] = gy;
        } else {
          const double q = -(gx * un + gy * vn);
          j[0] = gx * xn, j[stride] = gx * yn, j[2 * stride] = gx, j[3 * stride] = gy * xn,
          j[4 * stride] = gy * yn, j[5 * stride] = gy, j[6 * stride] = q * xn,
          j[7 * stride] = q * yn;
        }
        tvs[n] = trow[x];
        ivs[n] = iv;
        ++n;
      }
      if (n == 0) continue;
      // a . b for four b at once (four independent running sums: one would wait on its own
      // additions), a null b standing for all ones.
      auto dots = [n](const double* a, std::array<const double*, 4> b,
                      std::array<double*, 4> into) {
        std::array<double, 4> total{};
        fourDots(n, a, b[0], b[1], b[2], b[3], total);
        for (int e = 0; e < 4; ++e) *into[e] += total[e];
      };
      // Each Jacobian row against the rows after it, T, I and ones (the plain sum), four a loop.
      thread_local std::vector<double> ones;
      if (ones.size() < stride) ones.assign(stride, 1.0);
      double scratch = 0;  // where a group's unused slots go
      for (int k = 0; k < K; ++k) {
        const double* jk = jac + k * stride;
        std::array<std::pair<const double*, double*>, K + 3> with;
        std::size_t count = 0;
        for (int l = k; l < K; ++l) with[count++] = {jac + l * stride, &sums.hessian(k, l)};
        with[count++] = {tvs, &sums.gt[k]};
        with[count++] = {ivs, &sums.gi[k]};
        with[count++] = {ones.data(), &sums.g[k]};
        for (std::size_t q = 0; q < count; q += 4) {
          std::array<const double*, 4> b;
          std::array<double*, 4> into;
          for (std::size_t e = 0; e < 4; ++e) {
            const bool used = q + e < count;
            b[e] = used ? with[q + e].first : jk;
            into[e] = used ? with[q + e].second : &scratch;
          }
          dots(jk, b, into);
        }
      }
      std::array<double, 4> tSums{}, iSums{};
      dots(tvs, {tvs, ivs, ones.data(), ones.data()}, {&tSums[0], &tSums[1], &tSums[2], &scratch});
      dots(ivs, {ivs, ones.data(), ones.data(), ones.data()},
           {&iSums[0], &iSums[1], &scratch, &scratch});
      sums.n += n, sums.t += tSums[2], sums.tt += tSums[0], sums.ti += tSums[1], sums.i += iSums[1],
          sums.ii += iSums[0];
    }
  });
  EccSums<K> sums;
  for (const EccSums<K>& part : parts) {
    sums.n += part.n, sums.t += part.t, sums.tt += part.tt, sums.i += part.i, sums.ii += part.ii,
        sums.ti += part.ti;
    sums.g += part.g, sums.gt += part.gt, sums.gi += part.gi, sums.hessian += part.hessian;
  }
  return sums;
}

// Scaled coordinates: xn = (x - c) / s, the same for both frames (one level, one size), centred
// and about [-1, 1].
struct ScaledCoordinates {
  double cx, cy, s;
  Homography toScaled;
  ScaledCoordinates(int cols, int rows)
      : cx((cols - 1) / 2.0),
        cy((rows - 1) / 2.0),
        s(std::max(cols, rows) / 2.0),
        toScaled{{1 / s, 0, -cx / s, 0, 1 / s, -cy / s, 0, 0, 1}} {}
};

// Frame b's level packed for eccPass (EccSample), into the reused buffer.
void packEccImage(const cv::Mat& image, const cv::Mat& gradX, const cv::Mat& gradY,
                  const cv::Mat& mask, EccBuffers& buffers) {
  const int cols = image.cols, rows = image.rows;
  buffers.image.resize(static_cast<std::size_t>(cols) * rows);
  for (int y = 0; y < rows; ++y) {
    const float *v = image.ptr<float>(y), *gx = gradX.ptr<float>(y), *gy = gradY.ptr<float>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    EccSample* out = &buffers.image[static_cast<std::size_t>(y) * cols];
    for (int x = 0; x < cols; ++x) {
      const float u = m[x] ? 1.0f : 0.0f;
      out[x] = {v[x], gx[x] * u, gy[x] * u, u};
    }
  }
}

// What both fits start with: frame b's level packed, and its scaled coordinates.
ScaledCoordinates prepareEcc(const cv::Mat& image, const cv::Mat& gradX, const cv::Mat& gradY,
                             const cv::Mat& mask, EccBuffers& buffers) {
  packEccImage(image, gradX, gradY, mask, buffers);
  return ScaledCoordinates(image.cols, image.rows);
}

// One ECC iteration from a pass's sums (the Hessian's upper triangle is read): the correlation
// of the transform they were taken at, into rho, and the parameters' increment.
template <int K>
cv::Vec<double, K> eccStep(const EccSums<K>& sums, double& rho) {
  if (sums.n < K + 1) CV_Error(cv::Error::StsNoConv, "no overlap");
  const double tMean = sums.t / sums.n, iMean = sums.i / sums.n;
  const double tNorm2 = sums.tt - sums.n * tMean * tMean, iNorm2 = sums.ii - sums.n * iMean * iMean;
  const double correlation = sums.ti - sums.n * tMean * iMean;
  rho = correlation / std::sqrt(tNorm2 * iNorm2);
  if (!std::isfinite(rho)) CV_Error(cv::Error::StsNoConv, "no overlap");
  cv::Matx<double, K, K> hessian = sums.hessian;
  for (int k = 0; k < K; ++k)
    for (int l = 0; l < k; ++l) hessian(k, l) = hessian(l, k);
  // Projections of the zero-mean images (masked) onto the Jacobian.
  const cv::Vec<double, K> iProj = sums.gi - iMean * sums.g, tProj = sums.gt - tMean * sums.g;
  const cv::Matx<double, K, K> inverse = hessian.inv(cv::DECOMP_CHOLESKY);
  const cv::Vec<double, K> iHessian = inverse * iProj;
  const double lambdaN = iNorm2 - iProj.dot(iHessian);
  const double lambdaD = correlation - tProj.dot(iHessian);
  if (lambdaD <= 0) CV_Error(cv::Error::StsNoConv, "the correlation is going to be minimised");
  const double lambda = lambdaN / lambdaD;
  // The error image lambda T - I, projected: linear in the projections above.
  return inverse * (lambda * tProj - iProj);
}

// How far a step from homography a to b (scaled coordinates, s level pixels a unit, the level's
// centre at (cx, cy)) moves the level's corners, in its pixels.
double cornerMove(const double* a, const double* b, double cx, double cy, double s) {
  Homography ha, hb;
  std::copy(a, a + 9, ha.m.begin());
  std::copy(b, b + 9, hb.m.begin());
  double most = 0;
  for (double x : {-cx / s, cx / s})
    for (double y : {-cy / s, cy / s}) {
      const auto p = ha.apply(x, y), q = hb.apply(x, y);
      most = std::max(most, std::hypot(q[0] - p[0], q[1] - p[1]) * s);
    }
  return most;
}
// ECC has converged when a step moves no corner of the level by more than this (pixels): its
// last steps polish the correlation's sixth digit and move nothing a merge can see.
constexpr double kConvergedPx = 0.01;

// ECC's Gauss-Newton steps often overshoot: near the optimum each step reverses the one before
// and is a fixed share r of it (r about -0.7 for Memorial's homographies at full resolution, on
// align_bench's brackets alike), so a fit crawls to kConvergedPx by oscillating. Where a step
// reverses the one before (r, its projection on that step, below -0.1), it is shortened to
// 1 / (1 - r) of itself: for an iteration x' - x* = r (x - x*) that lands on x* (the step is
// (r - 1)(x - x*)). The fixed point is unchanged: a zero step stays zero. r under -0.95 (steps
// that grow) is taken as -0.95: the step is about halved. It halved the homography fits'
// iterations on Memorial and left align_bench's errors as they were (within 0.001 px).
template <int K>
void damp(cv::Vec<double, K>& step, const cv::Vec<double, K>& before) {
  const double norm2 = before.dot(before);
  if (!(norm2 > 0)) return;
  const double r = step.dot(before) / norm2;
  if (r < -0.1) step *= 1 / (1 - std::max(r, -0.95));
}

// ECC of `templ` (frame a's level) against frame b's level (`image`, its gradients gx, gy and
// `mask`, 255 where usable, all in b's pixels). Updates `local` (a's pixel -> b's); returns the
// correlation of the last transform evaluated; throws cv::Exception, as findTransformECC does,
// when there is no overlap or the update would minimise the correlation instead.
template <MotionModel M>
double eccFit(const cv::Mat& templ, const cv::Mat& image, const cv::Mat& gradX,
              const cv::Mat& gradY, const cv::Mat& mask, Homography& local,
              const cv::TermCriteria& criteria, EccBuffers& buffers) {
  constexpr int K = kParameters<M>;
  const int cols = image.cols, rows = image.rows;
  const ScaledCoordinates sc = prepareEcc(image, gradX, gradY, mask, buffers);
  const double cx = sc.cx, cy = sc.cy, s = sc.s;
  const Homography scaled = sc.toScaled * local * sc.toScaled.inverse();
  double h[9];
  for (int k = 0; k < 9; ++k) h[k] = scaled.m[k];
  if constexpr (M != MotionModel::Homography) h[6] = h[7] = 0;  // an affine start stays affine
  double rho = -1, last = -2;
  cv::Vec<double, K> previous;
  for (int iteration = 0; iteration < criteria.maxCount && std::abs(rho - last) >= criteria.epsilon;
       ++iteration) {
    const EccSums<K> sums =
        eccPass<M>(templ, buffers.image, cols, rows, h, cx, cy, s, buffers.threads);
    last = rho;
    cv::Vec<double, K> delta = eccStep(sums, rho);
    if (iteration > 0) damp(delta, previous);
    previous = delta;
    double before[9];
    std::copy(h, h + 9, before);
    if constexpr (M == MotionModel::Translation) {
      h[2] += delta[0], h[5] += delta[1];
    } else if constexpr (M == MotionModel::Similarity) {
      h[0] += delta[0], h[4] += delta[0], h[1] -= delta[1], h[3] += delta[1], h[2] += delta[2],
          h[5] += delta[3];
    } else {
      for (int k = 0; k < 8; ++k) h[k] += delta[k];
    }

    if (cornerMove(before, h, cx, cy, s) < kConvergedPx) break;
  }
  Homography fitted;
  for (int k = 0; k < 9; ++k) fitted.m[k] = h[k];
  local = sc.toScaled.inverse() * fitted * sc.toScaled;

  return rho;
}

// The rotation model in scaled coordinates (principal point at the frame's centre, focal length
// f in units of half the long side): H = diag(z f, z f, 1) R diag(1 / f, 1 / f, 1), normalised to
// H[8] = 1.
struct CameraTurn {
  cv::Matx33d rotation = cv::Matx33d::eye();
  double logZoom = 0, logFocal = 0;

  std::array<double, 9> homography() const {
    const double f = std::exp(logFocal), zf = std::exp(logZoom) * f;
    const cv::Matx33d h = cv::Matx33d(zf, 0, 0, 0, zf, 0, 0, 0, 1) * rotation *
                          cv::Matx33d(1 / f, 0, 0, 0, 1 / f, 0, 0, 0, 1);
    std::array<double, 9> out;
    for (int k = 0; k < 9; ++k) out[k] = h.val[k] / h.val[8];
    return out;
  }
  // The turn after an increment p (rotation about x, y, z; ln zoom; ln f).
  CameraTurn moved(const double* p) const {
    CameraTurn t = *this;
    // Rodrigues' formula: the rotation by |w| about w.
    const cv::Vec3d w(p[0], p[1], p[2]);
    const double angle = cv::norm(w);
    const cv::Matx33d cross(0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0);
    const double a = angle > 1e-12 ? std::sin(angle) / angle : 1.0;
    const double b = angle > 1e-6 ? (1 - std::cos(angle)) / (angle * angle) : 0.5;
    const cv::Matx33d r = cv::Matx33d::eye() + a * cross + b * (cross * cross);
    t.rotation = r * rotation;
    t.logZoom += p[3];
    t.logFocal += p[4];
    return t;
  }
  // The nearest turn to homography h (scaled coordinates) for focal length exp(logFocal):
  // K^-1 h K is diag(z, z, 1) R up to scale; R is the nearest rotation to it (SVD). residual:
  // how far K^-1 h K, with the zoom taken out, is from that rotation (Frobenius).
  static CameraTurn from(const double (&h)[9], double logFocal, double* residual = nullptr) {
    CameraTurn t;
    t.logFocal = logFocal;
    const double f = std::exp(logFocal);
    cv::Matx33d m = cv::Matx33d(1 / f, 0, 0, 0, 1 / f, 0, 0, 0, 1) * cv::Matx33d(h) *
                    cv::Matx33d(f, 0, 0, 0, f, 0, 0, 0, 1);
    auto rowNorm = [&](int r) {
      return std::sqrt(m(r, 0) * m(r, 0) + m(r, 1) * m(r, 1) + m(r, 2) * m(r, 2));
    };
    const double lambda = rowNorm(2), z = 0.5 * (rowNorm(0) + rowNorm(1)) / lambda;
    t.logZoom = std::log(z);
    for (int c = 0; c < 3; ++c) {
      m(0, c) /= z * lambda;
      m(1, c) /= z * lambda;
      m(2, c) /= lambda;
    }
    cv::Matx33d u, vt;
    cv::Matx31d w;
    cv::SVD::compute(m, w, u, vt);
    cv::Matx33d r = u * vt;
    if (cv::determinant(r) < 0) {
      for (int k = 0; k < 3; ++k) u(k, 2) = -u(k, 2);
      r = u * vt;
    }
    t.rotation = r;
    if (residual) *residual = cv::norm(m - r);
    return t;
  }
  // The turn nearest to h over focal lengths too: the one whose K^-1 h K is most nearly a zoomed
  // rotation, searched in ln f over fields of view of 10 to 150 degrees (a grid, then a golden
  // section); `preferred` wins ties (a homography with no perspective fits every f alike).
  static CameraTurn fitted(const double (&h)[9], double preferred) {
    auto cost = [&](double logF) {
      double r = 0;
      from(h, logF, &r);
      return r + 1e-9 * (logF - preferred) * (logF - preferred);
    };
    const double lo = std::log(1 / std::tan(75.0 * CV_PI / 180.0)),
                 hi = std::log(1 / std::tan(5.0 * CV_PI / 180.0));
    constexpr int kGrid = 48;
    double best = preferred, bestCost = cost(preferred);
    for (int i = 0; i <= kGrid; ++i) {
      const double x = lo + (hi - lo) * i / kGrid, c = cost(x);
      if (c < bestCost) best = x, bestCost = c;
    }
    double a = std::max(lo, best - (hi - lo) / kGrid), b = std::min(hi, best + (hi - lo) / kGrid);
    const double g = 0.5 * (std::sqrt(5.0) - 1);
    double x1 = b - g * (b - a), x2 = a + g * (b - a), c1 = cost(x1), c2 = cost(x2);
    for (int i = 0; i < 40; ++i) {
      if (c1 < c2) {
        b = x2, x2 = x1, c2 = c1, x1 = b - g * (b - a), c1 = cost(x1);
      } else {
        a = x1, x1 = x2, c1 = c2, x2 = a + g * (b - a), c2 = cost(x2);
      }
    }
    const double x = c1 < c2 ? x1 : x2;
    return from(h, (c1 < c2 ? c1 : c2) < bestCost ? x : best);
  }
};

// The focal length a rotation fit starts from, as a horizontal field of view: a phone's main
// camera or a standard zoom's wide end (about 65 degrees). It is fitted with the rest where the
// frames' perspective shows it; where it does not, the data do not depend on it.
constexpr double kStartFieldOfViewDegrees = 65.0;

// ECC for the rotation model: the homography's sums at the current turn, projected onto the
// turn's 5 parameters through the Jacobian of the normalised homography (by central
// differences): the sums are linear in each pixel's Jacobian row, so J_turn = J_h M gives
// Hessian M^T H M and projections M^T g. A small ridge on ln f keeps the step defined when the
// perspective is too weak to show the focal length (a pure roll).
double eccFitRotation(const cv::Mat& templ, const cv::Mat& image, const cv::Mat& gradX,
                      const cv::Mat& gradY, const cv::Mat& mask, Homography& local,
                      const cv::TermCriteria& criteria, EccBuffers& buffers) {
  constexpr int K = kRotationParameters;
  const int cols = image.cols, rows = image.rows;
  const ScaledCoordinates sc = prepareEcc(image, gradX, gradY, mask, buffers);
  const double cx = sc.cx, cy = sc.cy, s = sc.s;
  const Homography scaled = sc.toScaled * local * sc.toScaled.inverse();
  double h0[9];
  for (int k = 0; k < 9; ++k) h0[k] = scaled.m[k] / scaled.m[8];
  // Half the long side over tan(half the field of view), in units of half the long side.
  const double startFocal = 1.0 / std::tan(0.5 * kStartFieldOfViewDegrees * CV_PI / 180.0);
  // The turn the start stands for, its focal length included: a rotation fit refined from a
  // coarser level's, or from its half-pixels fit, keeps the focal length it found.
  // An affine start (a translation's or a similarity's) shows no focal length (it fits a
  // telephoto best): it starts from the usual lens.
  CameraTurn turn = std::abs(h0[6]) + std::abs(h0[7]) < 1e-6
                        ? CameraTurn::from(h0, std::log(startFocal))
                        : CameraTurn::fitted(h0, std::log(startFocal));
  double rho = -1, last = -2;
  cv::Vec<double, K> previous;
  double h[9];
  for (int iteration = 0; iteration < criteria.maxCount && std::abs(rho - last) >= criteria.epsilon;
       ++iteration) {
    const std::array<double, 9> hc = turn.homography();
    for (int k = 0; k < 9; ++k) h[k] = hc[k];
    const EccSums<8> sums = eccPass<MotionModel::Homography>(templ, buffers.image, cols, rows, h,
                                                             cx, cy, s, buffers.threads);
    if (sums.n < K + 1) CV_Error(cv::Error::StsNoConv, "no overlap");
    // M: d(h_k) / d(p_i), k < 8.
    cv::Matx<double, 8, K> jac;
    for (int i = 0; i < K; ++i) {
      constexpr double kStep = 1e-6;
      double p[K] = {0, 0, 0, 0, 0};
      p[i] = kStep;
      const std::array<double, 9> plus = turn.moved(p).homography();
      p[i] = -kStep;
      const std::array<double, 9> minus = turn.moved(p).homography();
      for (int k = 0; k < 8; ++k) jac(k, i) = (plus[k] - minus[k]) / (2 * kStep);
    }
    cv::Matx<double, 8, 8> hh = sums.hessian;
    for (int k = 0; k < 8; ++k)
      for (int l = 0; l < k; ++l) hh(k, l) = hh(l, k);
    EccSums<K> turnSums;
    turnSums.n = sums.n, turnSums.t = sums.t, turnSums.tt = sums.tt, turnSums.i = sums.i,
    turnSums.ii = sums.ii, turnSums.ti = sums.ti;
    turnSums.hessian = jac.t() * hh * jac;
    turnSums.g = jac.t() * sums.g, turnSums.gt = jac.t() * sums.gt, turnSums.gi = jac.t() * sums.gi;
    double trace = 0;
    for (int k = 0; k < K; ++k) trace += turnSums.hessian(k, k);
    turnSums.hessian(4, 4) += 1e-6 * trace;
    last = rho;
    cv::Vec<double, K> delta = eccStep(turnSums, rho);
    if (iteration > 0) damp(delta, previous);
    previous = delta;
    turn = turn.moved(delta.val);
    const std::array<double, 9> after = turn.homography();
    if (cornerMove(h, after.data(), cx, cy, s) < kConvergedPx) break;
  }

  const std::array<double, 9> hc = turn.homography();
  Homography fitted;
  for (int k = 0; k < 9; ++k) fitted.m[k] = hc[k];
  local = sc.toScaled.inverse() * fitted * sc.toScaled;
  return rho;
}

}  // namespace

// One ECC fit of `model`, from `h` (full-resolution coordinates), coarse to fine over levels
// top .. bottom; returns false when ECC does not converge. rho: the last level's correlation.
// `refining`: h is already this model's fit at the level above (else a simpler model's, or the
// MTB shift). train: the half of b's pixels to fit on (all when null).
bool fitEcc(const GradientPyramid& a, const GradientPyramid& b, MotionModel model, int top,
            int bottom, Homography& h, double& rho, EccBuffers& buffers, bool refining,
            const std::vector<cv::Mat>* train) {
  for (int l = top; l >= bottom; --l) {
    Homography local = atLevel(h, l);
    // The coarsest level converges from afar (60 iterations); a fit's first level, started from
    // a simpler model's estimate, has more to move (30: 15 there cost align_bench 0.05 px of its
    // mean error); the finer levels, and the refinement of a model fitted on the level above,
    // only polish (15: 30 at full resolution, from the chosen model's half-pixels fit one level
    // up, changed align_bench's mean error by under 0.002 px and cost a third of the time).
    const int iterations = l + 1 == static_cast<int>(a.magnitude.size()) ? 60
                           : l == top && !refining                       ? 30
                                                                         : 15;
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, iterations,
                                    1e-6);
    try {
      // ECC masks the warped frame only: frame a's clipping is carried into b's pixels through
      // the current estimate (a's pixel x is b's local(x)) and joined to b's own.
      cv::Mat fromA, mask;
      cv::Matx33d toB(local.m.data());
      cv::warpPerspective(a.unclipped[l], fromA, toB, b.unclipped[l].size(), cv::INTER_NEAREST,
                          cv::BORDER_CONSTANT, cv::Scalar(255));
      cv::bitwise_and(fromA, b.unclipped[l], mask);
      if (train) cv::bitwise_and(mask, (*train)[l], mask);
      const cv::Mat &templ = a.magnitude[l], &image = b.magnitude[l], &gx = b.gradX[l],
                    &gy = b.gradY[l];
      switch (model) {
        case MotionModel::Translation:
          rho = eccFit<MotionModel::Translation>(templ, image, gx, gy, mask, local, criteria,
                                                 buffers);
          break;
        case MotionModel::Similarity:
          rho =
              eccFit<MotionModel::Similarity>(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
        case MotionModel::Rotation:
          rho = eccFitRotation(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
        case MotionModel::Homography:
          rho =
              eccFit<MotionModel::Homography>(templ, image, gx, gy, mask, local, criteria, buffers);
          break;
      }
    } catch (const cv::Exception&) {
      // Not converging, or a singular update. A coarse level may hold too few unclipped edges to
      // converge (a sunset's sky): the next level starts from where this one started. The
      // finest level must converge.
      if (l > bottom) continue;
      return false;
    }
    if (!std::isfinite(rho)) return false;
    h = atFull(local, l);
  }
  return true;
}

}  // namespace probe::detail
