// Big brackets, as phones shoot them: nine 12 MP JPEGs (by default) through `probe assemble`
// beside OpenCV 4.6's pipeline (cv::imread, CalibrateDebevec, MergeDebevec, cv::imwrite), each
// as a whole process on the same files: wall time and peak memory (the child's ru_maxrss), then
// each pipeline's time split by stage, in a fresh child process per run (a warmed-up process
// would hide what a user pays: on these machines the first touch of fresh memory is a large
// part of the cost).
//
//   build/release/bin/big_bracket_bench [--width W] [--height H] [--frames N] [--runs N] [--keep
//   DIR] [DATA_DIR]
//
// The bracket is simulated from a lat-long probe of DATA_DIR (upscaled; a DoRF camera, noise of
// one code) and written as JPEG (quality 92) into a temporary folder, once per run of the bench.
// --keep DIR also copies it to DIR.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "bench_common.h"
#include "opencv_peer.h"
#include "probe/assemble/assemble.h"
#include "probe/assemble/deghost.h"
#include "probe/core/image_io.h"
#include "probe/simulate/simulate.h"
#include "process.h"
#include "support/paths.h"
#include "support/temp_dir.h"

#ifndef PROBE_CLI
#error "PROBE_CLI must be defined by the build"
#endif

namespace fs = std::filesystem;
using namespace probe;
using bench::Clock;
using bench::inChild;
using bench::probeProcess;
using bench::ProcessRun;
using bench::secondsSince;

namespace {

struct Stages {
  std::vector<std::string> names;
  std::vector<std::vector<double>> ms;  // per stage, per run
};

// Runs `pipeline` in a fresh child `runs` times; the child writes its stage times (ms, one per
// line) to `file`.
Stages stagesInChildren(int runs, const std::vector<std::string>& names,
                        const std::function<std::vector<double>()>& pipeline,
                        const fs::path& file) {
  Stages stages{names, std::vector<std::vector<double>>(names.size())};
  for (int r = 0; r < runs; ++r) {
    const ProcessRun run = inChild([&] {
      const std::vector<double> t = pipeline();
      std::ofstream out(file);
      for (double v : t) out << v << "\n";
      return out ? 0 : 1;
    });
    if (run.status != 0) {
      std::fprintf(stderr, "big_bracket_bench: a staged run failed\n");
      std::exit(1);
    }
    std::ifstream in(file);
    for (std::size_t s = 0; s < names.size(); ++s) {
      double v = 0;
      in >> v;
      stages.ms[s].push_back(v);
    }
  }
  return stages;
}

double msSince(Clock::time_point& t) {
  const double ms = secondsSince(t) * 1e3;
  t = Clock::now();
  return ms;
}

}  // namespace

int main(int argc, char** argv) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  int width = 4000, height = 3000, frames = 9, runs = 3;
  fs::path data = test::sharedData();
  fs::path keep;  // --keep DIR: a copy of the bracket (JPEGs and list) for profiling by hand
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--width" && i + 1 < argc)
      width = std::max(64, std::atoi(argv[++i]));
    else if (arg == "--height" && i + 1 < argc)
      height = std::max(64, std::atoi(argv[++i]));
    else if (arg == "--frames" && i + 1 < argc)
      frames = std::max(2, std::atoi(argv[++i]));
    else if (arg == "--runs" && i + 1 < argc)
      runs = std::max(1, std::atoi(argv[++i]));
    else if (arg == "--keep" && i + 1 < argc)
      keep = argv[++i];
    else
      data = arg;
  }

  // The bracket: a lat-long probe upscaled (bilinear) to the frame size, photographed. Made in
  // a child too: the parent must never start a thread pool (probe's or OpenCV's), whose workers
  // a forked child would not have.
  test::TempDir dir;
  const ProcessRun made = inChild([&] {
    const Image probe = readImage(data / "probes/latlong/city.exr");
    cv::Mat src(probe.height, probe.width, CV_32FC(probe.channels),
                const_cast<float*>(probe.pixels.data()));
    cv::Mat big;
    cv::resize(src, big, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
    Image scene(width, height, probe.channels);
    std::copy(big.ptr<float>(), big.ptr<float>() + scene.pixels.size(), scene.pixels.begin());
    SimulateOptions options;
    options.stops.clear();
    for (int j = 0; j < frames; ++j) options.stops.push_back(j - (frames - 1) / 2.0);
    const SimulatedBracket sim = simulateBracket(scene, loadDorfCurves(data / "crf")[50], options);
    std::ofstream list(dir / "exposures.txt");
    for (int j = 0; j < frames; ++j) {
      const std::string name = std::to_string(j) + ".jpg";
      WriteOptions write;
      write.jpegQuality = 92;
      writeCodeImage(dir / name, sim.bracket.images[j], write);
      list << name << " " << sim.bracket.exposures[j] << "\n";
    }
    return list ? 0 : 1;
  });
  if (made.status != 0) {
    std::fprintf(stderr, "big_bracket_bench: could not make the bracket\n");
    return 1;
  }
  const fs::path list = dir / "exposures.txt";
  if (!keep.empty()) {
    fs::create_directories(keep);
    for (const auto& entry : fs::directory_iterator(dir.path()))
      fs::copy_file(entry.path(), keep / entry.path().filename(),
                    fs::copy_options::overwrite_existing);
    std::printf("# the bracket is kept in %s\n", keep.string().c_str());
  }
  const bench::ListedBracket listed = bench::readListed(list);
  const std::vector<fs::path>& files = listed.files;
  const std::vector<float>& times = listed.times;

  std::printf("# Big brackets: %d frames of %d x %d (%.1f MP) JPEG\n\n", frames, width, height,
              width * static_cast<double>(height) / 1e6);
  std::printf(
      "Median of %d runs, each a fresh process; %u hardware threads. Peak memory is the "
      "process's maximum resident set (ru_maxrss).\n\n",
      runs, std::thread::hardware_concurrency());

  // 1. Whole processes.
  std::vector<double> tOurs, mOurs, tPlain, mPlain, tCv, mCv;
  for (int r = 0; r < runs; ++r) {
    const ProcessRun ours = probeProcess(
        {"assemble", "--list", list.string(), "-q", "-o", (dir / "probe.exr").string()});
    const ProcessRun plain = probeProcess({"assemble", "--list", list.string(), "--no-deghost",
                                           "-q", "-o", (dir / "plain.exr").string()});
    const ProcessRun cv =
        inChild([&] { return bench::openCvPipeline(listed, dir / "opencv.exr") ? 0 : 1; });
    if (ours.status != 0 || plain.status != 0 || cv.status != 0) {
      std::fprintf(stderr, "big_bracket_bench: probe exited %d and %d, OpenCV's pipeline %d\n",
                   ours.status, plain.status, cv.status);
      return 1;
    }
    tOurs.push_back(ours.seconds);
    mOurs.push_back(ours.peakMiB);
    tPlain.push_back(plain.seconds);
    mPlain.push_back(plain.peakMiB);
    tCv.push_back(cv.seconds);
    mCv.push_back(cv.peakMiB);
  }
  std::printf("## Whole process, decode to written EXR\n\n");
  std::printf("| | wall time | peak memory |\n|---|---:|---:|\n");
  std::printf("| `probe assemble` (default: deghosting; half EXR, PIZ) | %.2f s | %.0f MiB |\n",
              bench::median(tOurs), bench::median(mOurs));
  std::printf("| `probe assemble --no-deghost` (the work OpenCV does) | %.2f s | %.0f MiB |\n",
              bench::median(tPlain), bench::median(mPlain));
  std::printf(
      "| OpenCV imread + CalibrateDebevec + MergeDebevec + imwrite (float EXR) | %.2f s | %.0f MiB "
      "|\n",
      bench::median(tCv), bench::median(mCv));
  std::printf("| ratio probe --no-deghost / OpenCV | %.2f (%.1fx faster) | %.2f |\n",
              bench::median(tPlain) / bench::median(tCv),
              bench::median(tCv) / bench::median(tPlain),
              bench::median(mPlain) / bench::median(mCv));
  std::printf("| ratio probe (deghosting) / OpenCV | %.2f (%.1fx faster) | %.2f |\n\n",
              bench::median(tOurs) / bench::median(tCv), bench::median(tCv) / bench::median(tOurs),
              bench::median(mOurs) / bench::median(mCv));

  // 2. Stages, each pipeline in a fresh child.
  const Stages ours = stagesInChildren(
      runs, {"decode", "levels + time check", "sampling + solve", "deghost", "merge", "write"},
      [&] {
        std::vector<double> t;
        auto clock = Clock::now();
        Bracket bracket = loadBracketFromList(list);
        t.push_back(msSince(clock));
        const SensorLevels levels = estimateLevels(bracket);
        checkExposureOrder(bracket, levels);
        t.push_back(msSince(clock));
        const ResponseCurve curve = recoverResponseDebevec(bracket, levels);
        t.push_back(msSince(clock));
        const DeghostResult motion = detectMotion(bracket, curve, levels);
        t.push_back(msSince(clock));
        // As `probe assemble` does: each band merged as it is written (the time in the merge
        // is the merge stage, the rest the write).
        Merger merger(bracket, curve, levels, motion.masks);
        Image layout;
        layout.width = merger.width();
        layout.height = merger.height();
        layout.channels = merger.channels();
        layout.channelNames = defaultChannelNames(layout.channels);
        WriteOptions write;
        write.exrCompression = "piz";
        std::vector<float> band;
        double mergeMs = 0;
        writeImageRows(
            dir / "staged.exr", layout,
            [&](int y0, int y1) {
              auto start = Clock::now();
              band.resize(static_cast<std::size_t>(y1 - y0) * layout.width * layout.channels);
              merger.merge(y0, y1, band.data());
              mergeMs += msSince(start);
              return band.data();
            },
            write);
        const double mergeAndWrite = msSince(clock);
        t.push_back(mergeMs);
        t.push_back(mergeAndWrite - mergeMs);
        return t;
      },
      dir / "stages.txt");
  const Stages cv = stagesInChildren(
      runs, {"decode", "CalibrateDebevec", "MergeDebevec", "write"},
      [&] {
        std::vector<double> t;
        auto clock = Clock::now();
        std::vector<cv::Mat> images;
        for (const auto& f : files) images.push_back(cv::imread(f.string()));
        t.push_back(msSince(clock));
        cv::Mat response, hdr;
        cv::createCalibrateDebevec()->process(images, response, times);
        t.push_back(msSince(clock));
        cv::createMergeDebevec()->process(images, hdr, times, response);
        t.push_back(msSince(clock));
        cv::imwrite((dir / "opencv-staged.exr").string(), hdr);
        t.push_back(msSince(clock));
        return t;
      },
      dir / "stages.txt");
  std::printf(
      "## By stage (ms, median)\n\n| probe stage | ms | OpenCV stage | ms "
      "|\n|---|---:|---|---:|\n");
  const std::size_t rows = std::max(ours.names.size(), cv.names.size());
  double sumOurs = 0, sumCv = 0;
  // One table row's two cells for stage s of a pipeline (empty past its stages).
  auto cells = [](const Stages& stages, std::size_t s,
                  double& sum) -> std::pair<std::string, std::string> {
    if (s >= stages.names.size()) return {"", ""};
    const double v = bench::median(stages.ms[s]);
    sum += v;
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.0f", v);
    return {stages.names[s], buffer};
  };
  for (std::size_t s = 0; s < rows; ++s) {
    const auto [a, ta] = cells(ours, s, sumOurs);
    const auto [b, tb] = cells(cv, s, sumCv);
    std::printf("| %s | %s | %s | %s |\n", a.c_str(), ta.c_str(), b.c_str(), tb.c_str());
  }
  std::printf("| **sum** | **%.0f** | **sum** | **%.0f** |\n\n", sumOurs, sumCv);
  return 0;
}
