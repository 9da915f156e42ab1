// Two photos of a chrome ball 90 degrees apart merged into one lat-long (`probe convert A B
// --views`, layout/views.h), against the environment the simulator photographed and against
// either photo unwrapped alone (the plain way, and the peer for time): the error over the
// sphere, over its bright texels and the rest, where the photographers stand, and the yaw found
// from the images.
//
//   build/release/bin/views_bench [RUNS] (medians of RUNS timings, default 3; ../shared/data beside
//   the checkout)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/layout/views.h"
#include "support/paths.h"
#include "support/two_views.h"

using namespace probe;

namespace {

// Texels brighter than 10x the median luminance (lamps, windows, the sun), and the rest.
void splitBright(const Image& truth, std::vector<char>& bright, std::vector<char>& rest) {
  std::vector<float> lum(truth.pixelCount());
  for (std::size_t p = 0; p < lum.size(); ++p) {
    const float* c = truth.pixels.data() + p * truth.channels;
    lum[p] = luminance(c[0], c[1], c[2]);
  }
  std::vector<float> sorted = lum;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const float median = sorted[sorted.size() / 2];
  bright.resize(lum.size()), rest.resize(lum.size());
  for (std::size_t p = 0; p < lum.size(); ++p)
    bright[p] = lum[p] > 10 * median, rest[p] = !bright[p];
}

double shareOfSphere(const std::vector<char>& mask, int width) {
  const LayoutGeometry g = LayoutGeometry::of(Layout::LatLong, width, width / 2);
  double in = 0, all = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const double w = solidAnglePerPixel(g, x + 0.5, y + 0.5);
      all += w;
      if (mask[static_cast<std::size_t>(y) * g.width + x]) in += w;
    }
  return in / all;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  constexpr int kWidth = 512;
  std::printf(
      "# Two chrome-ball views 90 degrees apart (ball of radius 200 px, reflectance 0.6, the "
      "photographer "
      "in its centre, 4 x 4 rays per pixel) merged into a %d x %d lat-long\n\n",
      kWidth, kWidth / 2);
  std::printf(
      "Error: solid-angle weighted relative RMS against the photographed environment (resampled to "
      "the "
      "same lat-long), over the sphere, over its bright texels (above 10x the median luminance) "
      "and over "
      "the rest. Photographers: the texels where either view differs by over 1 %% from the same "
      "view "
      "photographed without a photographer; \"clean\" is the merge of those views without, the "
      "best a "
      "mask could do there. Times: median of %d, one process, warm.\n\n",
      runs);
  std::printf(
      "| probe | distance (diameters) | merged | view a | view b | bright: merged / a / b | rest: "
      "merged / a / b "
      "| photographers: share of the sphere; merged / clean / a / b | yaw from 80 / from nothing "
      "(true 90) | "
      "merge ms (yaw given / estimated) | one view ms "
      "|\n|---|---:|---:|---:|---:|---|---|---|---|---|---:|\n");
  for (const char* name : {"city", "lobby", "forest", "studio"}) {
    for (double distance : {3.0, 6.0}) {
      const Image probe =
          readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
      const LayoutGeometry source = LayoutGeometry::of(Layout::LatLong, probe.width, probe.height);
      const Image env =
          convertLayout(Environment(probe, source), LayoutGeometry::of(Layout::LatLong, 1024, 512));
      const Image truth =
          convertLayout(Environment(env, LayoutGeometry::of(Layout::LatLong, 1024, 512)),
                        LayoutGeometry::of(Layout::LatLong, kWidth, kWidth / 2));
      const test::BallView a = test::photographBall(env, 0, distance, 4),
                           b = test::photographBall(env, 90, distance, 4);
      const std::vector<Environment> views = {Environment(a.image, a.geometry),
                                              Environment(b.image, b.geometry)};
      BallViewOptions given;
      given.refineYaw = false;
      given.refineTilt = false;
      std::vector<double> tGiven, tEstimated, tOne;
      Image merged, onlyA, onlyB;
      BallViewReport near, anywhere;
      for (int r = 0; r < runs + 1; ++r) {  // the first run warms up
        auto t0 = bench::Clock::now();
        merged = mergeBallViews(views, {0, 90}, kWidth, given);
        const double g = bench::secondsSince(t0) * 1e3;
        t0 = bench::Clock::now();
        mergeBallViews(views, {}, kWidth, {}, &anywhere);
        const double e = bench::secondsSince(t0) * 1e3;
        t0 = bench::Clock::now();
        onlyA = test::unwrapView(a, 0, kWidth);
        const double o = bench::secondsSince(t0) * 1e3;
        if (r == 0) continue;
        tGiven.push_back(g), tEstimated.push_back(e), tOne.push_back(o);
      }
      onlyB = test::unwrapView(b, 90, kWidth);
      mergeBallViews(views, {0, 80}, kWidth, {}, &near);
      // The photographers: where either view shows one (against the same views photographed
      // without), and the merge of the views without.
      auto all = [](const Vec3&) { return true; };
      const test::BallView cleanA = test::photographBall(env, 0, distance, 4, false),
                           cleanB = test::photographBall(env, 90, distance, 4, false);
      std::vector<char> photographers, bright, rest;
      test::markPhotographer(a, cleanA, 0, kWidth, photographers);
      test::markPhotographer(b, cleanB, 90, kWidth, photographers);
      const Image clean = mergeBallViews(
          {Environment(cleanA.image, cleanA.geometry), Environment(cleanB.image, cleanB.geometry)},
          {0, 90}, kWidth, given);
      splitBright(truth, bright, rest);

      auto errors = [&](const std::vector<char>& where) {
        char text[96];
        std::snprintf(
            text, sizeof text, "%.4f / %.4f / %.4f", test::relativeRms(merged, truth, where),
            test::relativeRms(onlyA, truth, where), test::relativeRms(onlyB, truth, where));
        return std::string(text);
      };
      std::printf(
          "| %s | %.0f | %.4f | %.4f | %.4f | %s | %s | %.1f%%; %.4f / %.4f / %.4f / %.4f | %.2f / "
          "%.2f | "
          "%.0f / %.0f | %.0f |\n",
          name, distance, test::relativeRms(merged, truth, all),
          test::relativeRms(onlyA, truth, all), test::relativeRms(onlyB, truth, all),
          shareOfSphere(bright, kWidth) > 0 ? errors(bright).c_str() : "none", errors(rest).c_str(),
          100 * shareOfSphere(photographers, kWidth),
          test::relativeRms(merged, truth, photographers),
          test::relativeRms(clean, truth, photographers),
          test::relativeRms(onlyA, truth, photographers),
          test::relativeRms(onlyB, truth, photographers), near.yawDegrees[1],
          anywhere.yawDegrees[1], bench::median(tGiven), bench::median(tEstimated),
          bench::median(tOne));
      std::fflush(stdout);
    }
  }
  std::printf(
      "\n# The second photo from a camera held higher and tilted: view b turned by pitch 4 and "
      "roll -3 "
      "degrees besides its yaw of 90 (4 diameters), merged with the turn refined from the images "
      "(the "
      "default) and with the yaw alone\n\n");
  std::printf(
      "| probe | found yaw / pitch / roll (true 90 / 4 / -3) | merged error | yaw alone refined | "
      "merge ms | yaw "
      "alone ms |\n|---|---|---:|---:|---:|---:|\n");
  for (const char* name : {"city", "lobby", "forest", "studio"}) {
    const Image probe =
        readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    const LayoutGeometry source = LayoutGeometry::of(Layout::LatLong, probe.width, probe.height);
    const Image env =
        convertLayout(Environment(probe, source), LayoutGeometry::of(Layout::LatLong, 1024, 512));
    const Image truth =
        convertLayout(Environment(env, LayoutGeometry::of(Layout::LatLong, 1024, 512)),
                      LayoutGeometry::of(Layout::LatLong, kWidth, kWidth / 2));
    const test::BallView a = test::photographBall(env, 0, 4, 4),
                         b = test::photographBall(env, 90, 4, 4, true, 4, -3);
    const std::vector<Environment> views = {Environment(a.image, a.geometry),
                                            Environment(b.image, b.geometry)};
    BallViewOptions yawOnly;
    yawOnly.refineTilt = false;
    std::vector<double> tTurn, tYaw;
    Image merged, level;
    BallViewReport found;
    for (int r = 0; r < runs + 1; ++r) {
      auto t0 = bench::Clock::now();
      merged = mergeBallViews(views, {0, 90}, kWidth, {}, &found);
      const double t = bench::secondsSince(t0) * 1e3;
      t0 = bench::Clock::now();
      level = mergeBallViews(views, {0, 90}, kWidth, yawOnly);
      const double y = bench::secondsSince(t0) * 1e3;
      if (r == 0) continue;
      tTurn.push_back(t), tYaw.push_back(y);
    }
    auto all = [](const Vec3&) { return true; };
    std::printf("| %s | %.2f / %.2f / %.2f | %.4f | %.4f | %.0f | %.0f |\n", name,
                found.yawDegrees[1], found.pitchDegrees[1], found.rollDegrees[1],
                test::relativeRms(merged, truth, all), test::relativeRms(level, truth, all),
                bench::median(tTurn), bench::median(tYaw));
    std::fflush(stdout);
  }
  return 0;
}
