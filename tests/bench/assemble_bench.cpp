// `probe assemble` against OpenCV 4.6's photo module (CalibrateDebevec + MergeDebevec,
// CalibrateRobertson + MergeRobertson), run in the same process on the same data:
//
//   1. synthetic brackets with ground truth: the lat-long probes photographed by the simulator
//      under DoRF camera curves, 3 to 9 exposures 1 to 2 stops apart, noise 0.5 to 2 levels;
//   2. Memorial, held-out exposure: recover and merge without one frame, predict its codes;
//   3. Memorial against the paper authors' own radiance map;
//   4. wall time of the whole assembly, decode to written EXR.
//
//   5. exposure times off by up to 10 %, refined (--refine-times).
//
//   build/release/bin/assemble_bench [--cases N] [--runs N] [--section N] [DATA_DIR]
//
// Prints Markdown (the tables in docs/benchmarks.md come from it).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/photo.hpp>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "opencv_peer.h"
#include "probe/assemble/assemble.h"
#include "probe/assemble/exposure_check.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "process.h"
#include "support/clipping.h"
#include "support/paths.h"
#include "support/temp_dir.h"

namespace fs = std::filesystem;
using namespace probe;
using bench::Clock;
using bench::secondsSince;
using bench::timesOf;
using bench::toOpenCv;

namespace {

// OpenCV's response (256 x 1, CV_32FC3, BGR, linear exposure per code) as ln per channel (RGB).
std::vector<std::vector<double>> logOf(const cv::Mat& response) {
  std::vector<std::vector<double>> g(3, std::vector<double>(256));
  for (int z = 0; z < 256; ++z)
    for (int c = 0; c < 3; ++c)
      g[c][z] = std::log(static_cast<double>(response.at<cv::Vec3f>(z)[2 - c]));
  return g;
}

// RMS of g - g_true over the codes the bracket holds (0 < z < max), after removing the gauge
// offset per channel; codes where g is not finite are left out and counted.
double responseError(const std::vector<std::vector<double>>& g, const ResponseCurve& truth,
                     const Bracket& bracket, int* nonFinite) {
  const int channels = bracket.channels(), top = bracket.maxCode();
  std::vector<std::vector<std::uint8_t>> seen(channels, std::vector<std::uint8_t>(top + 1, 0));
  for (const CodeImage& im : bracket.images)
    for (std::size_t i = 0; i < im.sampleCount(); ++i) seen[i % channels][im.code(i)] = 1;
  double sum = 0;
  long count = 0;
  if (nonFinite) *nonFinite = 0;
  for (int c = 0; c < channels; ++c) {
    double offset = 0;
    int n = 0;
    for (int z = 1; z < top; ++z)
      if (seen[c][z] && std::isfinite(g[c][z])) {
        offset += g[c][z] - truth.g(c, z);
        ++n;
      }
    offset /= std::max(n, 1);
    for (int z = 1; z < top; ++z) {
      if (!seen[c][z]) continue;
      if (!std::isfinite(g[c][z])) {
        if (nonFinite) ++*nonFinite;
        continue;
      }
      const double d = g[c][z] - truth.g(c, z) - offset;
      sum += d * d;
      ++count;
    }
  }
  return std::sqrt(sum / std::max(count, 1L));
}

struct RadianceError {
  double median = 0, p90 = 0;
};

// |E - E_true| / E_true after one scale per channel (the median ratio), over pixels some
// exposure measures (noise-free irradiance within 0.005 .. 0.95 in every channel).
RadianceError radianceError(std::span<const float> e, int channels, const Image& truth,
                            const std::vector<std::uint8_t>& measured) {
  RadianceError out;
  std::vector<double> errors;
  for (int c = 0; c < channels; ++c) {
    std::vector<double> ratios;
    for (std::size_t p = 0; p < measured.size(); ++p) {
      const double est = e[p * channels + c], tru = truth.pixels[p * truth.channels + c];
      if (measured[p] && std::isfinite(est) && est > 0 && tru > 0) ratios.push_back(tru / est);
    }
    const double scale = bench::median(ratios);
    for (std::size_t p = 0; p < measured.size(); ++p) {
      if (!measured[p]) continue;
      const double est = e[p * channels + c], tru = truth.pixels[p * truth.channels + c];
      if (!(tru > 0)) continue;
      errors.push_back(std::isfinite(est) ? std::abs(scale * est - tru) / tru : 1.0);
    }
  }
  out.median = bench::median(errors);
  out.p90 = bench::quantile(errors, 0.9);
  return out;
}

std::vector<float> fromOpenCv(const cv::Mat& hdr) {
  std::vector<float> e(hdr.total() * 3);
  for (int y = 0; y < hdr.rows; ++y)
    for (int x = 0; x < hdr.cols; ++x) {
      const cv::Vec3f v = hdr.at<cv::Vec3f>(y, x);
      for (int c = 0; c < 3; ++c)
        e[(static_cast<std::size_t>(y) * hdr.cols + x) * 3 + c] = v[2 - c];
    }
  return e;
}

struct Row {
  double response[3];         // ours, OpenCV Debevec, OpenCV Robertson
  RadianceError radiance[4];  // ours, true-response floor, OpenCV Debevec, OpenCV Robertson
  double solveMs[3], mergeMs[3];
  int robertsonNaN = 0;
};

void synthetic(const fs::path& data, int cases) {
  const std::vector<CameraCurve> dorf = loadDorfCurves(data / "crf");
  std::vector<fs::path> probes;
  for (const auto& e : fs::directory_iterator(data / "probes/latlong"))
    if (e.path().extension() == ".exr") probes.push_back(e.path());
  std::sort(probes.begin(), probes.end());

  std::printf("## 1. Synthetic brackets with ground truth\n\n");
  std::printf(
      "The %zu lat-long probes photographed by `probe simulate` (8-bit) under %d DoRF "
      "curves. Response error: RMS of g - g_true (ln units) over the codes present, "
      "gauge removed. Radiance error: |E - E_true| / E_true after one scale per channel, "
      "over pixels some exposure measures. Floor: our merge with the true curve.\n\n",
      probes.size(), cases);
  std::printf(
      "| case | probe | curve | P | stops | noise | resp. ours | resp. CV-Deb | resp. CV-Rob "
      "| rad. ours | rad. floor | rad. CV-Deb | rad. CV-Rob | solve ms ours / CV-Deb / CV-Rob "
      "| merge ms ours / CV-Deb / CV-Rob |\n");
  std::printf("|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n");
  std::vector<Row> rows;
  const double spacings[] = {1.0, 1.5, 2.0};
  const double noises[] = {0.5, 1.0, 2.0};
  for (int i = 0; i < cases; ++i) {
    const fs::path& probePath = probes[i % probes.size()];
    const int curveIndex = (i * 37 + 11) % static_cast<int>(dorf.size());
    const int exposures = 3 + 2 * (i % 4);
    const double spacing = spacings[i % 3];
    const double noise = noises[(i / 4) % 3];
    Image radiance = readImage(probePath);
    SimulateOptions options;
    options.noise = noise;
    options.seed = static_cast<std::uint32_t>(i + 1);
    options.stops.clear();
    for (int j = 0; j < exposures; ++j)
      options.stops.push_back((j - (exposures - 1) / 2.0) * spacing);
    const SimulatedBracket sim = simulateBracket(radiance, dorf[curveIndex], options);
    const Bracket& bracket = sim.bracket;
    const int channels = bracket.channels();
    Image truth(radiance.width, radiance.height, channels);
    std::vector<std::uint8_t> measured(truth.pixelCount(), 0);
    for (std::size_t p = 0; p < truth.pixelCount(); ++p) {
      for (int c = 0; c < channels; ++c) {
        const float v = radiance.pixels[p * radiance.channels + c];
        truth.pixels[p * channels + c] =
            std::isfinite(v) && v > 0 ? static_cast<float>(v * sim.scale) : 0.0f;
      }
      for (double s : options.stops) {
        bool ok = true;
        for (int c = 0; c < channels; ++c) {
          const double x = truth.pixels[p * channels + c] * std::exp2(s);
          ok &= x > 0.005 && x < 0.95;
        }
        if (ok) measured[p] = 1;
      }
    }
    const ResponseCurve gTrue = trueResponse(dorf[curveIndex], 8, channels);
    Row row{};

    // probe
    auto t0 = Clock::now();
    const SensorLevels levels = estimateLevels(bracket);
    const ResponseCurve ours = recoverResponseDebevec(bracket, levels);
    row.solveMs[0] = secondsSince(t0) * 1e3;
    t0 = Clock::now();
    const Image merged = mergeExposures(bracket, ours, levels);
    row.mergeMs[0] = secondsSince(t0) * 1e3;
    row.response[0] = responseError(ours.logExposure, gTrue, bracket, nullptr);
    row.radiance[0] = radianceError(merged.pixels, channels, truth, measured);
    const Image floorMerge = mergeExposures(bracket, gTrue, levels);
    row.radiance[1] = radianceError(floorMerge.pixels, channels, truth, measured);

    // OpenCV
    const std::vector<cv::Mat> images = toOpenCv(bracket);
    const std::vector<float> times = timesOf(bracket);
    cv::Mat response, hdr;
    t0 = Clock::now();
    cv::createCalibrateDebevec()->process(images, response, times);
    row.solveMs[1] = secondsSince(t0) * 1e3;
    t0 = Clock::now();
    cv::createMergeDebevec()->process(images, hdr, times, response);
    row.mergeMs[1] = secondsSince(t0) * 1e3;
    row.response[1] = responseError(logOf(response), gTrue, bracket, nullptr);
    row.radiance[2] = radianceError(fromOpenCv(hdr), channels, truth, measured);

    t0 = Clock::now();
    cv::createCalibrateRobertson()->process(images, response, times);
    row.solveMs[2] = secondsSince(t0) * 1e3;
    t0 = Clock::now();
    cv::createMergeRobertson()->process(images, hdr, times, response);
    row.mergeMs[2] = secondsSince(t0) * 1e3;
    row.response[2] = responseError(logOf(response), gTrue, bracket, &row.robertsonNaN);
    row.radiance[3] = radianceError(fromOpenCv(hdr), channels, truth, measured);

    std::printf(
        "| %d | %s | %s | %d | %.1f | %.1f | %.4f | %.4f | %.4f%s | %.4f | %.4f | %.4f | %.4f "
        "| %.0f / %.0f / %.0f | %.0f / %.0f / %.0f |\n",
        i + 1, probePath.stem().string().c_str(), dorf[curveIndex].name.c_str(), exposures, spacing,
        noise, row.response[0], row.response[1], row.response[2],
        row.robertsonNaN ? (" (" + std::to_string(row.robertsonNaN) + " NaN)").c_str() : "",
        row.radiance[0].median, row.radiance[1].median, row.radiance[2].median,
        row.radiance[3].median, row.solveMs[0], row.solveMs[1], row.solveMs[2], row.mergeMs[0],
        row.mergeMs[1], row.mergeMs[2]);
    std::fflush(stdout);
    rows.push_back(row);
  }
  auto column = [&](auto get) {
    std::vector<double> v;
    for (const Row& r : rows) v.push_back(get(r));
    return bench::median(v);
  };
  const double respOurs = column([](const Row& r) { return r.response[0]; });
  const double respDeb = column([](const Row& r) { return r.response[1]; });
  const double respRob = column([](const Row& r) { return r.response[2]; });
  const double radOurs = column([](const Row& r) { return r.radiance[0].median; });
  const double radFloor = column([](const Row& r) { return r.radiance[1].median; });
  const double radDeb = column([](const Row& r) { return r.radiance[2].median; });
  const double radRob = column([](const Row& r) { return r.radiance[3].median; });
  const double p90Ours = column([](const Row& r) { return r.radiance[0].p90; });
  const double p90Floor = column([](const Row& r) { return r.radiance[1].p90; });
  const double p90Deb = column([](const Row& r) { return r.radiance[2].p90; });
  const double p90Rob = column([](const Row& r) { return r.radiance[3].p90; });
  std::printf("\nMedians over the %d cases:\n\n", cases);
  std::printf(
      "| | probe (Debevec on Ceres) | true-response floor | OpenCV Debevec | OpenCV Robertson |\n");
  std::printf("|---|---:|---:|---:|---:|\n");
  std::printf("| response error (ln) | %.4f | 0 | %.4f | %.4f |\n", respOurs, respDeb, respRob);
  std::printf("| radiance error, median | %.4f | %.4f | %.4f | %.4f |\n", radOurs, radFloor, radDeb,
              radRob);
  std::printf("| radiance error, 90th percentile | %.4f | %.4f | %.4f | %.4f |\n", p90Ours,
              p90Floor, p90Deb, p90Rob);
  std::printf("| solve ms | %.1f | | %.1f | %.1f |\n",
              column([](const Row& r) { return r.solveMs[0]; }),
              column([](const Row& r) { return r.solveMs[1]; }),
              column([](const Row& r) { return r.solveMs[2]; }));
  std::printf("| merge ms | %.1f | | %.1f | %.1f |\n\n",
              column([](const Row& r) { return r.mergeMs[0]; }),
              column([](const Row& r) { return r.mergeMs[1]; }),
              column([](const Row& r) { return r.mergeMs[2]; }));
  std::printf(
      "Ratios: response error ours / OpenCV Debevec **%.2f** (target <= 0.5); radiance error "
      "ours / OpenCV Debevec **%.2f** (target <= 0.75); ours / true-response floor **%.3f** "
      "(target <= 1.15).\n\n",
      respOurs / respDeb, radOurs / radDeb, radOurs / radFloor);
}

// The (fractional) code a curve gives ln exposure v: first crossing, for curves that may not be
// monotone (OpenCV's).
double invert(const std::vector<double>& g, double v) {
  if (!(v > g[0])) return 0;
  for (std::size_t z = 1; z < g.size(); ++z)
    if (g[z] >= v) {
      const double s = g[z] - g[z - 1];
      return static_cast<double>(z - 1) + (s > 0 ? (v - g[z - 1]) / s : 0);
    }
  return static_cast<double>(g.size() - 1);
}

bool pureBlue(const CodeImage& im, std::size_t p) {
  return im.code(3 * p) == 0 && im.code(3 * p + 1) == 0 && im.code(3 * p + 2) == 255;
}

Bracket memorialBracket(const fs::path& data) {
  return loadBracketFromList(data / "memorial/exposures.txt");
}

// The worst error of any frame's exposure ratio to the bracket's middle frame.
double worstRatioError(const std::vector<double>& t, const std::vector<double>& truth,
                       std::size_t ref) {
  double worst = 0;
  for (std::size_t j = 0; j < t.size(); ++j)
    worst = std::max(worst, std::abs((t[j] / t[ref]) / (truth[j] / truth[ref]) - 1));
  return worst;
}

void refinedTimes(const fs::path& data, int cases) {
  const std::vector<CameraCurve> dorf = loadDorfCurves(data / "crf");
  const Image scene = readImage(data / "probes/latlong/lobby.exr");
  std::printf("## 5. Exposure times off by up to 10 %% (`--refine-times`)\n\n");
  std::printf(
      "The lobby probe photographed under DoRF curves, 5 and 9 frames a stop apart, each "
      "listed time off its true one by a uniform +-10 %% (`probe simulate --time-error 0.1`). "
      "Error: the worst ratio of any frame to the middle one against the truth. OpenCV (and "
      "`probe assemble` without the flag) merge with the listed times. Joint: refined with "
      "the Debevec solve, whose data fix the ln ratios up to one common power that the "
      "listed times set; \"past the power\": the error once the best common power is taken "
      "out, what the images themselves determine. Known curve: through the camera's own "
      "curve (a saved response, `--response FILE.csv`), which fixes the power too.\n\n");
  std::printf(
      "| frames | cases | listed (median / worst) | joint (median / worst) | joint past the power "
      "(worst) | known curve (median / worst) | solve ms without / with |\n"
      "|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int frames : {5, 9}) {
    std::vector<double> listed, joint, shape, known, msPlain, msRefined;
    for (int k = 0; k < cases; ++k) {
      SimulateOptions options;
      options.stops.clear();
      for (int i = 0; i < frames; ++i) options.stops.push_back(i - frames / 2);
      options.seed = static_cast<std::uint32_t>(100 + k);
      options.timeError = 0.1;
      const CameraCurve& camera = dorf[static_cast<std::size_t>(k * 37 + 11) % dorf.size()];
      const SimulatedBracket sim = simulateBracket(scene, camera, options);
      const Bracket& b = sim.bracket;
      const std::size_t ref = b.byExposure()[b.size() / 2];
      const SensorLevels levels = estimateLevels(b);
      ResponseReport plain, report;
      recoverResponseDebevec(b, levels, {}, &plain);
      DebevecOptions d;
      d.refineExposures = true;
      recoverResponseDebevec(b, levels, d, &report);
      listed.push_back(worstRatioError(b.exposures, sim.trueExposures, ref));
      joint.push_back(worstRatioError(report.refinedExposures, sim.trueExposures, ref));
      double num = 0, den = 0;
      for (std::size_t j = 0; j < b.size(); ++j) {
        const double lt = std::log(sim.trueExposures[j] / sim.trueExposures[ref]);
        num += lt * std::log(report.refinedExposures[j] / report.refinedExposures[ref]);
        den += lt * lt;
      }
      std::vector<double> unpowered(b.size());
      for (std::size_t j = 0; j < b.size(); ++j)
        unpowered[j] = std::exp(
            std::log(report.refinedExposures[j] / report.refinedExposures[ref]) * den / num);
      shape.push_back(worstRatioError(unpowered, sim.trueExposures, ref));
      known.push_back(worstRatioError(
          refineExposuresWithCurve(b, trueResponse(camera, b.bits(), b.channels()), levels),
          sim.trueExposures, ref));
      msPlain.push_back(1e3 * plain.seconds);
      msRefined.push_back(1e3 * report.seconds);
    }
    auto worst = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    std::printf(
        "| %d | %d | %.1f %% / %.1f %% | %.2f %% / %.2f %% | %.2f %% | %.2f %% / %.2f %% | %.0f / "
        "%.0f |\n",
        frames, cases, 100 * bench::median(listed), 100 * worst(listed), 100 * bench::median(joint),
        100 * worst(joint), 100 * worst(shape), 100 * bench::median(known), 100 * worst(known),
        bench::median(msPlain), bench::median(msRefined));
  }
  std::printf("\n");
}

void memorialHeldOut(const fs::path& data) {
  const Bracket all = memorialBracket(data);
  std::printf("## 2. Memorial, held-out exposure\n\n");
  std::printf(
      "Recover and merge from all frames but one, predict the held-out frame's codes "
      "through the recovered curve; RMS in code levels over its pixels with 5 < Z < 250 "
      "(pure-blue border pixels left out).\n\n");
  std::printf(
      "| held out | seconds | probe | probe --no-deghost | deghosting's change | OpenCV Debevec | "
      "ratio |\n"
      "|---|---:|---:|---:|---:|---:|---:|\n");
  std::vector<double> ours, plain, theirs;
  int wins = 0;
  for (std::size_t h = 2; h <= 12; ++h) {
    Bracket b;
    for (std::size_t j = 0; j < all.size(); ++j)
      if (j != h) {
        b.images.push_back(all.images[j]);
        b.exposures.push_back(all.exposures[j]);
        b.files.push_back(all.files[j]);
      }
    AssembleOptions options;
    const AssembleResult result = assemble(b, options);
    options.deghost = false;
    const AssembleResult still = assemble(b, options);
    const std::vector<cv::Mat> images = toOpenCv(b);
    const std::vector<float> times = timesOf(b);
    cv::Mat response, hdr;
    cv::createCalibrateDebevec()->process(images, response, times);
    cv::createMergeDebevec()->process(images, hdr, times, response);
    const auto gcv = logOf(response);
    const CodeImage& held = all.images[h];
    const double lt = std::log(all.exposures[h]);
    double s1 = 0, s2 = 0, s3 = 0;
    long n = 0;
    for (int y = 0; y < held.height; ++y)
      for (int x = 0; x < held.width; ++x) {
        const std::size_t pixel = static_cast<std::size_t>(y) * held.width + x;
        if (pureBlue(held, pixel)) continue;
        const float* e = result.radiance.pixel(x, y);
        const float* e3 = still.radiance.pixel(x, y);
        const cv::Vec3f ecv = hdr.at<cv::Vec3f>(y, x);
        for (int c = 0; c < 3; ++c) {
          const int zc = held.code(3 * pixel + c);
          if (zc <= 5 || zc >= 250) continue;
          const double p1 = result.curve.code(c, std::log(e[c]) + lt);
          const double p3 = still.curve.code(c, std::log(e3[c]) + lt);
          s3 += (p3 - zc) * (p3 - zc);
          const double p2 = invert(gcv[c], std::log(ecv[2 - c]) + lt);
          s1 += (p1 - zc) * (p1 - zc);
          s2 += (p2 - zc) * (p2 - zc);
          ++n;
        }
      }
    ours.push_back(std::sqrt(s1 / n));
    plain.push_back(std::sqrt(s3 / n));
    theirs.push_back(std::sqrt(s2 / n));
    wins += ours.back() < theirs.back();
    std::printf("| %s | %s | %.2f | %.2f | %+.1f %% | %.2f | %.2f |\n",
                all.files[h].filename().string().c_str(), formatSeconds(all.exposures[h]).c_str(),
                ours.back(), plain.back(), 100 * (ours.back() / plain.back() - 1), theirs.back(),
                ours.back() / theirs.back());
  }
  std::printf("| **mean** | | **%.2f** | **%.2f** | **%+.1f %%** | **%.2f** | **%.2f** |\n\n",
              bench::mean(ours), bench::mean(plain),
              100 * (bench::mean(ours) / bench::mean(plain) - 1), bench::mean(theirs),
              bench::mean(ours) / bench::mean(theirs));
  std::printf(
      "probe is lower on %d of %zu frames; mean %.0f %% lower (target: every frame, at least 25 "
      "%%).\n\n",
      wins, ours.size(), 100 * (1 - bench::mean(ours) / bench::mean(theirs)));
}

void memorialReference(const fs::path& data) {
  const Bracket all = memorialBracket(data);
  const AssembleResult result = assemble(all, AssembleOptions{});
  const std::vector<cv::Mat> images = toOpenCv(all);
  const std::vector<float> times = timesOf(all);
  cv::Mat response, hdr, rresponse, rhdr;
  cv::createCalibrateDebevec()->process(images, response, times);
  cv::createMergeDebevec()->process(images, hdr, times, response);
  cv::createCalibrateRobertson()->process(images, rresponse, times);
  cv::createMergeRobertson()->process(images, rhdr, times, rresponse);
  const Image reference = readImage(data / "memorial/memorial.hdr");
  std::vector<std::uint8_t> use(reference.pixelCount(), 1);
  for (const CodeImage& im : all.images)
    for (std::size_t p = 0; p < use.size(); ++p)
      if (pureBlue(im, p)) use[p] = 0;
  for (std::size_t p = 0; p < use.size(); ++p)
    for (int c = 0; c < 3; ++c)
      if (!(reference.pixels[p * 3 + c] > 0)) use[p] = 0;
  const RadianceError ours = radianceError(result.radiance.pixels, 3, reference, use);
  const RadianceError deb = radianceError(fromOpenCv(hdr), 3, reference, use);
  const RadianceError rob = radianceError(fromOpenCv(rhdr), 3, reference, use);
  std::printf("## 3. Memorial against the authors' radiance map\n\n");
  std::printf(
      "Median relative difference to `memorial.hdr` after one scale per channel, on the "
      "pixels that are never pure-blue border.\n\n");
  std::printf("| | probe | OpenCV Debevec | OpenCV Robertson |\n|---|---:|---:|---:|\n");
  std::printf("| median | %.1f %% | %.1f %% | %.1f %% |\n", 100 * ours.median, 100 * deb.median,
              100 * rob.median);
  std::printf("| 90th percentile | %.1f %% | %.1f %% | %.1f %% |\n\n", 100 * ours.p90,
              100 * deb.p90, 100 * rob.p90);
}

void wallTime(const fs::path& data, int runs) {
  test::TempDir dir;
  const fs::path list = data / "memorial/exposures.txt";
  const bench::ListedBracket listed = bench::readListed(list);
  const double tOurs = bench::medianMs(runs, [&] {
    Bracket bracket = loadBracketFromList(list);
    const AssembleResult result = assemble(bracket, AssembleOptions{});
    WriteOptions write;
    write.exrCompression = "piz";  // what `probe assemble` writes by default (lossless)
    writeImage(dir / "probe.exr", result.radiance, write);
  });
  const double tCv =
      bench::medianMs(runs, [&] { bench::openCvPipeline(listed, dir / "opencv.exr"); });
  std::printf("## 4. Wall time on Memorial, decode to written EXR\n\n");
  std::printf("Median of %d runs after a warm-up, %u hardware threads.\n\n", runs,
              std::thread::hardware_concurrency());
  std::printf(
      "probe: read (OpenImageIO), levels, sampling, Debevec on Ceres, merge, half EXR "
      "(PIZ, lossless). OpenCV: cv::imread, CalibrateDebevec, MergeDebevec, cv::imwrite "
      "(float EXR).\n\n");
  std::printf(
      "| probe assemble | OpenCV imread + CalibrateDebevec + MergeDebevec + imwrite | ratio |\n");
  std::printf("|---:|---:|---:|\n| %.0f ms | %.0f ms | %.2f (%.1fx faster) |\n\n", tOurs, tCv,
              tOurs / tCv, tCv / tOurs);
}

// Whole processes on Memorial (issue 26): `probe assemble` with its defaults (deghosting on),
// without deghosting, with --align, and OpenCV's pipeline as a program of its own (this bench
// again, `--opencv-pipeline`: cv::imread, CalibrateDebevec, MergeDebevec, cv::imwrite), runs
// alternating, medians. A user pays start-up, decode and write.
void wholeProcess(const fs::path& data, int runs, const std::string& self) {
  test::TempDir dir;
  const std::string list = (data / "memorial/exposures.txt").string();
  const std::string out = (dir / "probe.exr").string();
  std::vector<double> plain, noDeghost, aligned, opencv;
  for (int r = 0; r < runs + 1; ++r) {  // the first round warms the caches and is not counted
    // With and without deghosting in turn first, so that neither always follows the same run.
    bench::ProcessRun a, b;
    if (r % 2) {
      a = bench::probeProcess({"assemble", "--list", list, "-o", out});
      b = bench::probeProcess({"assemble", "--list", list, "-o", out, "--no-deghost"});
    } else {
      b = bench::probeProcess({"assemble", "--list", list, "-o", out, "--no-deghost"});
      a = bench::probeProcess({"assemble", "--list", list, "-o", out});
    }
    const bench::ProcessRun c =
        bench::probeProcess({"assemble", "--list", list, "-o", out, "--align"});
    const bench::ProcessRun d =
        bench::programProcess(self, {"--opencv-pipeline", list, (dir / "cv.exr").string()});
    if (a.status || b.status || c.status || d.status) {
      std::printf("(a run failed: %d %d %d %d)\n", a.status, b.status, c.status, d.status);
      return;
    }
    if (r == 0) continue;
    plain.push_back(a.seconds);
    noDeghost.push_back(b.seconds);
    aligned.push_back(c.seconds);
    opencv.push_back(d.seconds);
  }
  const double p = bench::median(plain), n = bench::median(noDeghost), al = bench::median(aligned),
               cv = bench::median(opencv);
  std::printf("## 7. Memorial as whole processes (issue 26)\n\n");
  std::printf(
      "Median of %d runs after a warm-up round, alternating, %u hardware threads: start-up, "
      "decode, the "
      "job and the write.\n\n",
      runs, std::thread::hardware_concurrency());
  std::printf(
      "| | seconds | over OpenCV's pipeline | over probe --no-deghost |\n|---|---:|---:|---:|\n");
  std::printf("| probe assemble (defaults: deghosting on) | %.3f | %.2f (%.2fx faster) | %.3f |\n",
              p, p / cv, cv / p, p / n);
  std::printf("| probe assemble --no-deghost | %.3f | %.2f | 1 |\n", n, n / cv);
  std::printf("| probe assemble --align | %.3f | %.2f | %.2f |\n", al, al / cv, al / n);
  std::printf("| OpenCV imread + CalibrateDebevec + MergeDebevec + imwrite | %.3f | 1 | |\n\n", cv);
  std::printf(
      "Bars: defaults at least 2x faster than OpenCV's pipeline; deghosting a still bracket under "
      "10 %%; "
      "--align at most 1.5 s or 1.2x the time without it.\n\n");
}

void jpegClipping(const fs::path& data) {
  std::printf("## 6. JPEG clipping at lamps (issue 26)\n\n");
  std::printf(
      "The gazing ball's phone bracket (6 JPEGs, 1/30 .. 1/442 s; the window and the ceiling fan's "
      "light "
      "clipped in the shortest frame). Per pixel, the channels clipped in every frame (250 or more "
      "in the "
      "shortest: JPEG rings 248..255 round a clip) and those measured under it. Spread: the "
      "clipped "
      "channels' max / min - 1 over pixels with two or more; above: the share of pixels with both "
      "where "
      "a measured channel comes out over a clipped one. Bar: spread at most 2 %% (median), 5 %% "
      "(90th), "
      "above at most 1 %%.\n\n");
  Bracket bracket = loadBracketFromList(data / "real-balls/byeongkyupark-gazingball/exposures.txt");
  const AssembleResult result = assemble(bracket, AssembleOptions{});
  const test::ClippedLampStats ours = test::clippedLampStats(bracket, result.radiance);
  const std::vector<cv::Mat> images = toOpenCv(bracket);
  const std::vector<float> times = timesOf(bracket);
  cv::Mat response, hdr;
  cv::createCalibrateDebevec()->process(images, response, times);
  cv::createMergeDebevec()->process(images, hdr, times, response);
  Image cv(bracket.width(), bracket.height(), 3);
  const std::vector<float> merged = fromOpenCv(hdr);
  cv.pixels.assign(merged.begin(), merged.end());
  const test::ClippedLampStats peer = test::clippedLampStats(bracket, cv);
  std::printf(
      "| | pixels with 2+ clipped channels | spread median | spread 90th | pixels clipped and "
      "measured | "
      "measured above a clipped one |\n|---|---:|---:|---:|---:|---:|\n");
  auto row = [](const char* name, const test::ClippedLampStats& st) {
    std::printf("| %s | %llu | %.2f %% | %.2f %% | %llu | %.2f %% |\n", name,
                static_cast<unsigned long long>(st.someClipped), 100 * st.spreadMedian,
                100 * st.spreadP90, static_cast<unsigned long long>(st.mixed),
                100 * st.measuredAbove);
  };
  row("probe assemble", ours);
  row("OpenCV Debevec", peer);
  std::printf(
      "\nprobe's levels: saturation %d, %d, %d (clip %d less %d codes of JPEG ringing, measured on "
      "%d pixels "
      "inside clipped areas); report: %llu neutral lamps, %llu shared lower bounds\n\n",
      result.levels.saturation[0], result.levels.saturation[1], result.levels.saturation[2],
      result.levels.clip[0], result.levels.ringing, result.levels.ringingSamples,
      static_cast<unsigned long long>(result.merge.neutralLowerBounds),
      static_cast<unsigned long long>(result.merge.sharedLowerBounds));
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  if (argc == 4 && std::string(argv[1]) == "--opencv-pipeline")  // section 7's peer, as a process
    return bench::openCvPipeline(bench::readListed(argv[2]), argv[3]) ? 0 : 1;
  int cases = 24, runs = 5, section = 0;  // 0: every section
  fs::path data = test::sharedData();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--cases" && i + 1 < argc)
      cases = std::max(1, std::atoi(argv[++i]));
    else if (arg == "--section" && i + 1 < argc)
      section = std::atoi(argv[++i]);
    else if (arg == "--runs" && i + 1 < argc)
      runs = std::max(1, std::atoi(argv[++i]));
    else
      data = arg;
  }
  cv::setRNGSeed(1);
  std::printf("# probe assemble against OpenCV %s\n\n", CV_VERSION);
  auto wanted = [&](int n) { return section == 0 || section == n; };
  if (wanted(1)) synthetic(data, cases);
  if (wanted(2)) memorialHeldOut(data);
  if (wanted(3)) memorialReference(data);
  if (wanted(4)) wallTime(data, runs);
  if (wanted(5)) refinedTimes(data, std::max(4, cases / 2));
  if (wanted(6)) jpegClipping(data);
  if (wanted(7)) wholeProcess(data, runs, fs::read_symlink("/proc/self/exe").string());
  return 0;
}
