// GGX prefiltering (`probe prefilter`, lighting/prefilter.h): each level against the brute-force
// sum over every source texel (the plain reference, run in the same process on the same cube:
// error and time), on the shared lat-longs and on analytic probes; then the time of the whole
// chain at the sizes issue 13 names, per level and as a whole process, beside the anchors the
// issue quotes (cmft 4.5 s, cmgen 4.9 s for 256-texel faces from a 1024 x 512 lat-long).
//
//   build/release/bin/prefilter_bench [RUNS] [--big] (RUNS: timings per median, default 3; --big
//   also times 4096 x 2048 to 1024-texel faces; ../shared/data beside the checkout)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <glm/geometric.hpp>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/lighting/prefilter.h"
#include "support/paths.h"

using namespace probe;

namespace {

struct LevelError {
  double rms = 0, worst = 0;
};

LevelError against(const Cubemap& source, const Cubemap& level, double roughness, double* referenceMs) {
  const auto t0 = bench::Clock::now();
  double num = 0, den = 0, worst = 0;
  const int n = level.size;
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 d = glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / n, (y + 0.5) / n));
        const auto want = prefilterReference(source, roughness, d);
        const float* got = level.faces[f].pixel(x, y);
        double e2 = 0, w2 = 0;
        for (int c = 0; c < 3; ++c) e2 += (got[c] - want[c]) * (got[c] - want[c]), w2 += want[c] * want[c];
        num += e2, den += w2;
        worst = std::max(worst, std::sqrt(e2 / std::max(w2, 1e-30)));
      }
  if (referenceMs) *referenceMs = bench::secondsSince(t0) * 1e3;
  return {std::sqrt(num / den), worst};
}

Cubemap cubeOf(const Image& latlong, int size) {
  return convertToCubemap(Environment(latlong, LayoutGeometry::of(Layout::LatLong, latlong.width, latlong.height)),
                          size);
}

Cubemap analytic(int size, bool sun) {
  Cubemap cube(size, 3);
  const Vec3 towards = glm::normalize(Vec3(0.3, 0.6, -0.5));
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const Vec3 d = glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / size, (y + 0.5) / size));
        float* c = cube.faces[f].pixel(x, y);
        const float base = static_cast<float>(0.5 + 0.5 * d.y);
        c[0] = c[1] = c[2] = sun && glm::dot(d, towards) > std::cos(2.0 * std::numbers::pi / 180) ? 1e5f : base;
      }
  return cube;
}

void timeChain(const char* what, const Image& latlong, int size, int runs, const std::string& file) {
  const Cubemap cube = cubeOf(latlong, size);
  PrefilterReport report;
  std::vector<std::vector<double>> perLevel;
  std::vector<double> total;
  for (int r = 0; r < runs + 1; ++r) {
    const auto t0 = bench::Clock::now();
    prefilterGgx(cube, {}, &report);
    const double ms = bench::secondsSince(t0) * 1e3;
    if (r == 0) continue;  // warm-up
    total.push_back(ms);
    perLevel.resize(report.levels.size());
    for (std::size_t l = 0; l < report.levels.size(); ++l) perLevel[l].push_back(report.levels[l].milliseconds);
  }
  std::vector<double> process;
  const std::string out = (std::filesystem::temp_directory_path() / "prefilter_bench.ktx2").string();
  for (int r = 0; r < runs; ++r) {
    const std::string command = std::string(PROBE_CLI) + " prefilter -q '" + file + "' -o '" + out + "'";
    const auto t0 = bench::Clock::now();
    if (std::system(command.c_str()) != 0) std::printf("(%s failed)\n", command.c_str());
    process.push_back(bench::secondsSince(t0) * 1e3);
  }
  std::filesystem::remove(out);
  std::printf("\n## %s: %d x %d lat-long to %d-texel faces, %zu levels\n\n", what, latlong.width, latlong.height, size,
              report.levels.size());
  std::printf("| level | face | roughness | groups per texel | ms (median of %d) |\n|---:|---:|---:|---:|---:|\n", runs);
  for (std::size_t l = 0; l < report.levels.size(); ++l)
    std::printf("| %zu | %d | %.4g | %.0f | %.1f |\n", l, report.levels[l].size, report.levels[l].roughness,
                report.levels[l].groupsPerTexel, bench::median(perLevel[l]));
  std::printf("\nchain in process: %.0f ms; whole process (`probe prefilter`, read, cube map, chain, KTX2 write): "
              "%.0f ms (median of %d)\n",
              bench::median(total), bench::median(process), runs);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 3;
  bool big = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--big") == 0) big = true;
    else runs = std::max(1, std::atoi(argv[i]));
  }
  constexpr int kSize = 64;
  std::printf("# GGX prefiltering against the brute-force sum\n\n");
  std::printf("Each probe as a %d-texel cube map, prefiltered at the default tolerance (0.3); every texel of every "
              "level against the brute-force sum over all %d source texels (prefilterReference). Error: relative RMS "
              "over the level's texels (RGB) and the worst texel's relative error; issue 13's bar is 1 %% and 5 %%. "
              "Times: one run, ms, the chain against the reference summed over its levels.\n\n",
              kSize, 6 * kSize * kSize);
  std::printf("| probe | level 1 | level 2 | level 3 | level 4 | level 5 | level 6 | chain ms | brute force ms |\n"
              "|---|---|---|---|---|---|---|---:|---:|\n");
  auto row = [&](const std::string& name, const Cubemap& cube) {
    const auto t0 = bench::Clock::now();
    const std::vector<Cubemap> chain = prefilterGgx(cube);
    const double ms = bench::secondsSince(t0) * 1e3;
    double reference = 0;
    std::printf("| %s |", name.c_str());
    for (std::size_t l = 1; l < chain.size(); ++l) {
      double r = 0;
      const LevelError e = against(cube, chain[l], prefilterRoughness(static_cast<int>(l), static_cast<int>(chain.size())), &r);
      reference += r;
      std::printf(" %.3f %% / %.2f %% |", 100 * e.rms, 100 * e.worst);
    }
    std::printf(" %.0f | %.0f |\n", ms, reference);
    std::fflush(stdout);
  };
  row("uniform-ish sky with a 4 degree sun 10^5 over it", analytic(kSize, true));
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"}) {
    const Image probe = readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    row(name, cubeOf(probe, kSize));
  }

  // The sizes the issue times: a lat-long resampled from the studio probe.
  const Image studio = readImage(test::sharedData() / "probes/latlong/studio.exr");
  const LayoutGeometry source = LayoutGeometry::of(Layout::LatLong, studio.width, studio.height);
  const Image large = convertLayout(Environment(studio, source), LayoutGeometry::of(Layout::LatLong, 1024, 512));
  const std::string file = (std::filesystem::temp_directory_path() / "prefilter_bench_1024.exr").string();
  writeImage(file, large);
  timeChain("1024 x 512", large, 256, runs, file);
  std::filesystem::remove(file);
  std::printf("\nanchors (issue 13, the same job measured on this kind of machine): cmft 4.5 s single-threaded for its "
              "Phong radiance chain, cmgen 4.9 s for its five-level GGX chain; bar: 0.45 s\n");
  if (big) {
    const Image huge = convertLayout(Environment(studio, source), LayoutGeometry::of(Layout::LatLong, 4096, 2048));
    const std::string bigFile = (std::filesystem::temp_directory_path() / "prefilter_bench_4096.exr").string();
    writeImage(bigFile, huge);
    timeChain("4096 x 2048", huge, 1024, 1, bigFile);
    std::filesystem::remove(bigFile);
    std::printf("\nbar: 4 s\n");
  }
  return 0;
}
