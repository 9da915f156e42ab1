// After the registration (align.h): each frame resampled onto the reference's grid with its
// coverage, and the crop to what every frame covers.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "../core/parallel.h"
#include "align_detail.h"
#include "probe/assemble/align.h"
#include "probe/core/error.h"

namespace probe {

using detail::transformDistanceMax;

void warpFrame(CodeImage& im, std::vector<std::uint8_t>& coverage, const Homography& toFrame,
               int outWidth, int outHeight) {
  assert(outWidth > 0 && outHeight > 0);
  assert(coverage.empty() || coverage.size() == im.pixelCount());
  const int width = im.width, height = im.height, channels = im.channels;
  const std::size_t outPixels = static_cast<std::size_t>(outWidth) * outHeight;
  const cv::Size outSize(outWidth, outHeight);
  const int top = im.maxCode();
  cv::Matx33d map(toFrame.m.data());
  // warpPerspective with WARP_INVERSE_MAP: out(x) = in(map(x)), map = output -> frame.
  const int flags = cv::WARP_INVERSE_MAP;
  // Coverage: the source mask shrunk by a pixel (bicubic reads one pixel before and two after
  // the sample point), warped bilinearly; covered where it stays whole.
  cv::Mat source(height, width, CV_8U, cv::Scalar(255));
  if (!coverage.empty())
    for (std::size_t p = 0; p < im.pixelCount(); ++p) source.data[p] = coverage[p] ? 255 : 0;
  cv::erode(source, source, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat covered;
  cv::warpPerspective(source, covered, map, outSize, cv::INTER_LINEAR | flags, cv::BORDER_CONSTANT,
                      cv::Scalar(0));
  std::vector<std::uint8_t> mask(outPixels);
  for (std::size_t p = 0; p < mask.size(); ++p) mask[p] = covered.data[p] == 255;
  CodeImage warped(outWidth, outHeight, channels, im.bitsPerSample);
  if (im.packed()) {
    warped.bytes.assign(outPixels * channels, 0);
    std::vector<std::uint16_t>().swap(warped.codes);
  }
  for (int c = 0; c < channels; ++c) {
    cv::Mat plane(height, width, CV_32F), clipped(height, width, CV_8U);
    for (std::size_t p = 0; p < im.pixelCount(); ++p) {
      const uint16_t z = im.code(p * channels + c);
      plane.at<float>(static_cast<int>(p)) = z;
      clipped.data[p] = z >= top ? 255 : 0;
    }
    cv::Mat out, clippedOut;
    cv::warpPerspective(plane, out, map, outSize, cv::INTER_CUBIC | flags, cv::BORDER_REPLICATE);
    // A clipped code's irradiance is unknown: any sample whose 4 x 4 footprint reaches one is
    // marked clipped too (the footprint: the clipped mask grown by 2 px, sampled bilinearly).
    cv::dilate(clipped, clipped, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
    cv::warpPerspective(clipped, clippedOut, map, outSize, cv::INTER_NEAREST | flags,
                        cv::BORDER_REPLICATE);
    for (std::size_t p = 0; p < outPixels; ++p) {
      const float v = out.at<float>(static_cast<int>(p));
      uint16_t z = static_cast<uint16_t>(std::clamp(std::lround(v), 0L, static_cast<long>(top)));
      if (clippedOut.data[p]) z = static_cast<uint16_t>(top);
      const std::size_t i = p * channels + c;
      const uint16_t kept = mask[p] ? z : 0;  // uncovered: 0, as takeCoverage leaves it
      if (warped.packed()) {
        warped.bytes[i] = static_cast<std::uint8_t>(kept);
      } else {
        warped.codes[i] = kept;
      }
    }
  }
  im.width = outWidth;
  im.height = outHeight;
  im.codes.swap(warped.codes);
  im.bytes.swap(warped.bytes);
  coverage = std::move(mask);
}

void warpBracket(Bracket& bracket, const std::vector<FrameRegistration>& registration,
                 int threads) {
  validateBracket(bracket);
  const int width = bracket.width(), height = bracket.height();
  const Homography identity;
  bool anyCoverage = !bracket.coverage.empty();
  for (std::size_t j = 0; j < bracket.size(); ++j)
    anyCoverage |= transformDistanceMax(registration[j].toFrame, identity, width, height) > 1e-6;
  if (!anyCoverage) return;
  bracket.coverage.resize(bracket.size());
  detail::parallelForEach(static_cast<int>(bracket.size()), threads, [&](int j) {
    if (transformDistanceMax(registration[j].toFrame, identity, width, height) <= 1e-6) return;
    warpFrame(bracket.images[j], bracket.coverage[j], registration[j].toFrame, width, height);
  });
}

PixelRect cropToCommonCoverage(Bracket& bracket) {
  validateBracket(bracket);
  const int width = bracket.width(), height = bracket.height();
  PixelRect best{0, 0, width, height};
  if (bracket.coverage.empty()) return best;
  // The largest rectangle of ones in the intersection mask: per row, the run of covered pixels
  // above each column is a histogram, whose largest rectangle a stack finds in one pass.
  std::vector<int> run(width + 1, 0);
  long bestArea = -1;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      bool all = true;
      const std::size_t p = static_cast<std::size_t>(y) * width + x;
      for (std::size_t j = 0; j < bracket.size() && all; ++j) all = bracket.covered(j, p);
      run[x] = all ? run[x] + 1 : 0;
    }
    std::vector<int> stack;
    for (int x = 0; x <= width; ++x) {
      const int h = x < width ? run[x] : 0;
      while (!stack.empty() && run[stack.back()] >= h) {
        const int height0 = run[stack.back()];
        stack.pop_back();
        const int left = stack.empty() ? 0 : stack.back() + 1;
        const long area = static_cast<long>(height0) * (x - left);
        if (area > bestArea) {
          bestArea = area;
          best = {left, y - height0 + 1, x - left, height0};
        }
      }
      if (x < width) stack.push_back(x);
    }
  }
  if (bestArea <= 0)
    throw Error("no pixel is covered by every frame of the bracket: nothing to crop to");
  const int channels = bracket.channels();
  for (CodeImage& im : bracket.images) {
    CodeImage crop(best.width, best.height, channels, im.bitsPerSample);
    crop.channelNames = im.channelNames;
    crop.attributes = im.attributes;
    const std::size_t row = static_cast<std::size_t>(best.width) * channels;
    auto cropRows = [&](const auto& from, auto& to) {
      to.resize(row * best.height);
      for (int y = 0; y < best.height; ++y)
        std::copy_n(from.begin() +
                        static_cast<std::ptrdiff_t>(
                            (static_cast<std::size_t>(best.y + y) * im.width + best.x) * channels),
                    row, to.begin() + static_cast<std::ptrdiff_t>(row * y));
    };
    if (im.packed()) {
      crop.codes.clear();
      cropRows(im.bytes, crop.bytes);  // compact frames stay compact
    } else {
      cropRows(im.codes, crop.codes);
    }
    im = std::move(crop);
  }
  bracket.coverage.clear();
  return best;
}

}  // namespace probe
