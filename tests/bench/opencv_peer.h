// Shared by the benchmarks that run OpenCV's photo module beside probe: the bracket as OpenCV
// takes it (8-bit BGR Mats, float seconds), an exposure list's files and times, and OpenCV's
// whole pipeline from files (imread, CalibrateDebevec, MergeDebevec, imwrite).
#pragma once

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/photo.hpp>
#include <vector>

#include "probe/assemble/bracket.h"

namespace probe::bench {

inline std::vector<cv::Mat> toOpenCv(const Bracket& bracket) {
  std::vector<cv::Mat> images;
  for (const CodeImage& im : bracket.images) {
    cv::Mat m(im.height, im.width, CV_8UC3);
    for (int y = 0; y < im.height; ++y) {
      auto* row = m.ptr<cv::Vec3b>(y);
      for (int x = 0; x < im.width; ++x)
        row[x] = cv::Vec3b(static_cast<uchar>(im.at(x, y, 2)), static_cast<uchar>(im.at(x, y, 1)),
                           static_cast<uchar>(im.at(x, y, 0)));
    }
    images.push_back(m);
  }
  return images;
}

inline std::vector<float> timesOf(const Bracket& bracket) {
  std::vector<float> t;
  for (double e : bracket.exposures) t.push_back(static_cast<float>(e));
  return t;
}

// An exposure list's files (resolved) and times, as OpenCV's pipeline reads them.
struct ListedBracket {
  std::vector<std::filesystem::path> files;
  std::vector<float> times;
};
inline ListedBracket readListed(const std::filesystem::path& list) {
  ListedBracket b;
  for (const auto& e : readExposureList(list)) {
    b.files.push_back(e.file);
    b.times.push_back(static_cast<float>(e.seconds));
  }
  return b;
}

// OpenCV's pipeline, decode to written EXR (set OPENCV_IO_ENABLE_OPENEXR first). False when the
// write fails.
inline bool openCvPipeline(const ListedBracket& bracket, const std::filesystem::path& output) {
  std::vector<cv::Mat> images;
  for (const auto& f : bracket.files) images.push_back(cv::imread(f.string()));
  cv::Mat response, hdr;
  cv::createCalibrateDebevec()->process(images, response, bracket.times);
  cv::createMergeDebevec()->process(images, hdr, bracket.times, response);
  return cv::imwrite(output.string(), hdr);
}

}  // namespace probe::bench
