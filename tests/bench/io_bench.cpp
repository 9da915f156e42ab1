// Image decoding and `probe info`'s statistics, beside peers run in the same process on the
// same files: OpenCV's cv::imread for decoding, a full std::sort for the percentiles.
//
//   build/release/bin/io_bench [--runs N] [DATA_DIR]
//
// Prints a Markdown table: median wall time of N runs after one warm-up run (the first touch
// of fresh memory is slow on these machines), the ratio to the peer, and the largest
// difference between our result and the peer's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/layout/detect.h"
#include "support/paths.h"

namespace fs = std::filesystem;
using probe::bench::medianMs;

namespace {

// Largest |a - b| / max(|a|, |b|, 1e-6) between our decode and OpenCV's (BGR, 8/16/32-bit).
double decodeDifference(const probe::Image& ours, const cv::Mat& theirs) {
  if (theirs.empty() || theirs.cols != ours.width || theirs.rows != ours.height ||
      theirs.channels() != ours.channels)
    return std::nan("");
  cv::Mat f;
  const double scale = theirs.depth() == CV_8U    ? 1.0 / 255
                       : theirs.depth() == CV_16U ? 1.0 / 65535
                                                  : 1.0;
  theirs.convertTo(f, CV_32F, scale);
  double worst = 0;
  const int c = ours.channels;
  for (int y = 0; y < ours.height; ++y) {
    const float* row = f.ptr<float>(y);
    for (int x = 0; x < ours.width; ++x) {
      for (int k = 0; k < c; ++k) {
        const int theirsChannel = c >= 3 && k < 3 ? 2 - k : k;  // BGR
        const double a = ours.at(x, y, k), b = row[x * c + theirsChannel];
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        worst = std::max(worst, std::abs(a - b) / std::max({std::abs(a), std::abs(b), 1e-6}));
      }
    }
  }
  return worst;
}

// The plain reference for the percentiles: sort everything.
std::array<double, 3> sortedPercentiles(const probe::Image& image) {
  std::vector<float> lum = probe::luminanceImage(image), positive;
  for (float v : lum)
    if (std::isfinite(v) && v > 0) positive.push_back(v);
  std::sort(positive.begin(), positive.end());
  auto at = [&](double q) {
    return positive[static_cast<std::size_t>(q * static_cast<double>(positive.size() - 1) + 0.5)];
  };
  return {at(0.001), at(0.999), std::log2(at(0.999) / at(0.001))};
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);  // OpenCV 4.6 reads EXR only when asked
  int runs = 7;
  fs::path data = probe::test::sharedData();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--runs" && i + 1 < argc)
      runs = std::max(1, std::atoi(argv[++i]));
    else
      data = arg;
  }
  std::vector<fs::path> files;
  for (const char* folder : {"probes/latlong", "probes/cross", "probes/angular", "memorial"})
    for (const auto& e : fs::directory_iterator(data / folder))
      if (e.path().extension() == ".exr" || e.path().extension() == ".hdr" ||
          e.path().filename() == "memorial0068.png")
        files.push_back(e.path());
  std::sort(files.begin(), files.end());

  std::printf(
      "Decode: probe::readImage (OpenEXR for .exr, libpng for the usual PNGs, the OpenImageIO "
      "module for the rest) against cv::imread, median of %d runs\n\n",
      runs);
  std::printf("| file | pixels | probe ms | OpenCV ms | ratio | max rel. diff |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  std::vector<double> ratios;
  for (const fs::path& file : files) {
    probe::Image ours;
    cv::Mat theirs;
    const double tOurs = medianMs(runs, [&] { ours = probe::readImage(file); });
    const double tTheirs = medianMs(runs, [&] {
      theirs = cv::imread(file.string(), cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
    });
    ratios.push_back(tOurs / tTheirs);
    std::printf("| %s | %zu | %.2f | %.2f | %.2f | %.2g |\n", file.filename().string().c_str(),
                ours.pixelCount(), tOurs, tTheirs, tOurs / tTheirs, decodeDifference(ours, theirs));
  }
  std::sort(ratios.begin(), ratios.end());
  std::printf("\nMedian time ratio probe / OpenCV: %.2f\n\n", ratios[ratios.size() / 2]);

  std::printf("Statistics of `probe info` (selection) against a full sort, median of %d runs\n\n",
              runs);
  std::printf("| file | probe stats ms | sort ms | ratio | range error (stops) | layout ms |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  for (const fs::path& file : files) {
    const probe::Image image = probe::readImage(file);
    if (image.channels < 3) continue;
    probe::LuminanceStats stats;
    std::array<double, 3> reference{};
    const double tOurs = medianMs(runs, [&] { stats = probe::luminanceStats(image); });
    const double tSort = medianMs(runs, [&] { reference = sortedPercentiles(image); });
    probe::LayoutGuess guess;
    const double tLayout = medianMs(runs, [&] { guess = probe::detectLayout(image); });
    std::printf("| %s | %.2f | %.2f | %.2f | %.2g | %.2f |\n", file.filename().string().c_str(),
                tOurs, tSort, tOurs / tSort, std::abs(stats.dynamicRangeStops - reference[2]),
                tLayout);
  }

  // Whole processes, as a user pays them: start-up, decode, report. An EXR and a bracket's
  // usual PNG never open the OpenImageIO module; a JPEG does, and pays its 261 libraries' symbol
  // binding.
  std::printf("\nWhole processes (`probe`, median of %d runs)\n\n| command | ms |\n|---|---:|\n",
              runs);
  const std::string png = (data / "memorial/memorial0068.png").string();
  const std::string exr = (data / "probes/latlong/city.exr").string();
  const std::string jpeg = (data / "real-balls/olapietka-livingroom/rec1.jpg").string();
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"probe --version", "--version"},
      {"probe info city.exr (OpenEXR)", "info '" + exr + "'"},
      {"probe info memorial0068.png (libpng)", "info '" + png + "'"},
      {"probe info rec1.jpg, 147 x 147 (opens the OpenImageIO module)", "info '" + jpeg + "'"}};
  for (const auto& [label, args] : commands) {
    const std::string command = std::string(PROBE_CLI) + " " + args + " > /dev/null 2>&1";
    bool failed = false;
    const double ms = medianMs(runs, [&] { failed |= std::system(command.c_str()) != 0; });
    std::printf("| %s | %.0f%s |\n", label.c_str(), ms, failed ? " (failed)" : "");
  }
  return 0;
}
