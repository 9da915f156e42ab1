// Two photos of a chrome ball 90 degrees apart merged into one lat-long (`probe convert A B
// --views`, layout/views.h), against the environment the simulator photographed and against
// either photo unwrapped alone (the plain way, and the peer for time): the error over the
// sphere, round the first photo's photographer, and the yaw found from the images.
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
#include "probe/layout/views.h"
#include "support/paths.h"
#include "support/two_views.h"

using namespace probe;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  constexpr int kWidth = 512;
  std::printf("# Two chrome-ball views 90 degrees apart (ball of radius 200 px, reflectance 0.6, the photographer "
              "in its centre, 4 x 4 rays per pixel) merged into a %d x %d lat-long\n\n",
              kWidth, kWidth / 2);
  std::printf("Error: solid-angle weighted relative RMS against the photographed environment (resampled to the "
              "same lat-long); photographer: within 30 degrees of view a's centre. Times: median of %d, one "
              "process, warm.\n\n",
              runs);
  std::printf("| probe | distance (diameters) | merged error | view a alone | view b alone | photographer: merged / "
              "view a / view b | yaw from 80 / from nothing (true 90) | merge ms (yaw given / estimated) | one view "
              "ms |\n|---|---:|---:|---:|---:|---|---|---|---:|\n");
  for (const char* name : {"city", "lobby", "forest", "studio"}) {
    for (double distance : {3.0, 6.0}) {
      const Image probe = readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
      const LayoutGeometry source = LayoutGeometry::of(Layout::LatLong, probe.width, probe.height);
      const Image env = convertLayout(Environment(probe, source), LayoutGeometry::of(Layout::LatLong, 1024, 512));
      const Image truth = convertLayout(Environment(env, LayoutGeometry::of(Layout::LatLong, 1024, 512)),
                                        LayoutGeometry::of(Layout::LatLong, kWidth, kWidth / 2));
      const test::BallView a = test::photographBall(env, 0, distance, 4), b = test::photographBall(env, 90, distance, 4);
      const std::vector<Environment> views = {Environment(a.image, a.geometry), Environment(b.image, b.geometry)};
      BallViewOptions given;
      given.refineYaw = false;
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
      auto all = [](const Vec3&) { return true; };
      auto photographer = [](const Vec3& d) { return test::angleBetweenDegrees(d, Vec3(0, 0, -1)) < 30; };
      std::printf("| %s | %.0f | %.4f | %.4f | %.4f | %.4f / %.4f / %.4f | %.2f / %.2f | %.0f / %.0f | %.0f |\n", name,
                  distance, test::relativeRms(merged, truth, all), test::relativeRms(onlyA, truth, all),
                  test::relativeRms(onlyB, truth, all), test::relativeRms(merged, truth, photographer),
                  test::relativeRms(onlyA, truth, photographer), test::relativeRms(onlyB, truth, photographer),
                  near.yawDegrees[1], anywhere.yawDegrees[1], bench::median(tGiven), bench::median(tEstimated),
                  bench::median(tOne));
      std::fflush(stdout);
    }
  }
  return 0;
}
