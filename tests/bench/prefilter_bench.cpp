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
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <glm/geometric.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "bench_common.h"
#include "probe/core/image_io.h"
#include "probe/layout/convert.h"
#include "probe/lighting/dfg.h"
#include "probe/lighting/prefilter.h"
#include "probe/lighting/sh.h"
#include "support/ibl_reference.h"
#include "support/paths.h"

using namespace probe;

namespace {

test::LevelError against(const Cubemap& source, const Cubemap& level, double roughness,
                         double* referenceMs) {
  const auto t0 = bench::Clock::now();
  const test::LevelError e = test::levelAgainstReference(source, level, roughness);
  if (referenceMs) *referenceMs = bench::secondsSince(t0) * 1e3;
  return e;
}

Cubemap cubeOf(const Image& latlong, int size) {
  return convertToCubemap(
      Environment(latlong, LayoutGeometry::of(Layout::LatLong, latlong.width, latlong.height)),
      size);
}

Cubemap analytic(int size, bool sun) {
  Cubemap cube(size, 3);
  const Vec3 towards = glm::normalize(Vec3(0.3, 0.6, -0.5));
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const Vec3 d = glm::normalize(
            cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / size, (y + 0.5) / size));
        float* c = cube.faces[f].pixel(x, y);
        const float base = static_cast<float>(0.5 + 0.5 * d.y);
        c[0] = c[1] = c[2] =
            sun && glm::dot(d, towards) > std::cos(2.0 * std::numbers::pi / 180) ? 1e5f : base;
      }
  return cube;
}

PrefilterOptions gOptions;  // --tolerance

void timeChain(const char* what, const Image& latlong, int size, int runs,
               const std::string& file) {
  const Cubemap cube = cubeOf(latlong, size);
  PrefilterReport report;
  std::vector<std::vector<double>> perLevel;
  std::vector<double> total;
  for (int r = 0; r < runs + 1; ++r) {
    const auto t0 = bench::Clock::now();
    prefilterGgx(cube, gOptions, &report);
    const double ms = bench::secondsSince(t0) * 1e3;
    if (r == 0) continue;  // warm-up
    total.push_back(ms);
    perLevel.resize(report.levels.size());
    for (std::size_t l = 0; l < report.levels.size(); ++l)
      perLevel[l].push_back(report.levels[l].milliseconds);
  }
  std::vector<double> process;
  const std::string out =
      (std::filesystem::temp_directory_path() / "prefilter_bench.ktx2").string();
  for (int r = 0; r < runs; ++r) {
    const std::string command = std::string(PROBE_CLI) + " prefilter -q '" + file + "' -o '" + out +
                                "' --tolerance " + std::to_string(gOptions.tolerance);
    const auto t0 = bench::Clock::now();
    if (std::system(command.c_str()) != 0) std::printf("(%s failed)\n", command.c_str());
    process.push_back(bench::secondsSince(t0) * 1e3);
  }
  std::filesystem::remove(out);
  std::printf("\n## %s: %d x %d lat-long to %d-texel faces, %zu levels\n\n", what, latlong.width,
              latlong.height, size, report.levels.size());
  std::printf(
      "| level | face | roughness | groups per texel | ms (median of %d) "
      "|\n|---:|---:|---:|---:|---:|\n",
      runs);
  for (std::size_t l = 0; l < report.levels.size(); ++l)
    std::printf("| %zu | %d | %.4g | %.0f | %.1f |\n", l, report.levels[l].size,
                report.levels[l].roughness, report.levels[l].groupsPerTexel,
                bench::median(perLevel[l]));
  std::printf(
      "\nchain in process: %.0f ms; whole process (`probe prefilter`, read, cube map, chain, KTX2 "
      "write): "
      "%.0f ms (median of %d)\n",
      bench::median(total), bench::median(process), runs);
  std::fflush(stdout);
}

// Filament's way: 1024 Hammersley points of D (n.h).
std::array<double, 2> dfgHammersley(double nv, double roughness, int samples) {
  const double alpha = roughness * roughness, a2 = alpha * alpha;
  const double vx = std::sqrt(1 - nv * nv), vz = nv;
  double a = 0, b = 0;
  for (int i = 0; i < samples; ++i) {
    std::uint32_t bits = static_cast<std::uint32_t>(i);
    bits = (bits << 16u) | (bits >> 16u);
    bits = ((bits & 0x55555555u) << 1u) | ((bits & 0xAAAAAAAAu) >> 1u);
    bits = ((bits & 0x33333333u) << 2u) | ((bits & 0xCCCCCCCCu) >> 2u);
    bits = ((bits & 0x0F0F0F0Fu) << 4u) | ((bits & 0xF0F0F0F0u) >> 4u);
    bits = ((bits & 0x00FF00FFu) << 8u) | ((bits & 0xFF00FF00u) >> 8u);
    const double u = (i + 0.5) / samples,
                 phi = 2 * std::numbers::pi * bits * 2.3283064365386963e-10;
    const double cos2 = (1 - u) / (1 + (a2 - 1) * u), ch = std::sqrt(cos2),
                 sh = std::sqrt(std::max(0.0, 1 - cos2));
    const double vh = vx * sh * std::cos(phi) + vz * ch, lz = 2 * vh * ch - vz;
    if (lz <= 0 || vh <= 0) continue;
    const double v =
        0.5 / (lz * std::sqrt(nv * nv * (1 - a2) + a2) + nv * std::sqrt(lz * lz * (1 - a2) + a2));
    const double g = v * 4 * lz * vh / ch, fc = std::pow(1 - vh, 5);
    a += g * (1 - fc), b += g * fc;
  }
  return {a / samples, b / samples};
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 3;
  bool big = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--big") == 0)
      big = true;
    else if (std::strcmp(argv[i], "--tolerance") == 0 && i + 1 < argc)
      gOptions.tolerance = std::atof(argv[++i]);
    else
      runs = std::max(1, std::atoi(argv[i]));
  }
  constexpr int kSize = 64;
  std::printf("# GGX prefiltering against the brute-force sum\n\n");
  std::printf(
      "Each probe as a %d-texel cube map, prefiltered at tolerance %g (the default); every texel "
      "of every "
      "level against the brute-force sum over all %d source texels (prefilterReference). Error: "
      "relative RMS "
      "over the level's texels (RGB) and the worst texel's relative error; issue 13's bar is 1 %% "
      "and 5 %%. "
      "Times: one run, ms, the chain against the reference summed over its levels.\n\n",
      kSize, gOptions.tolerance, 6 * kSize * kSize);
  std::printf(
      "| probe | level 1 | level 2 | level 3 | level 4 | level 5 | level 6 | chain ms | brute "
      "force ms |\n"
      "|---|---|---|---|---|---|---|---:|---:|\n");
  auto row = [&](const std::string& name, const Cubemap& cube) {
    const auto t0 = bench::Clock::now();
    const std::vector<Cubemap> chain = prefilterGgx(cube, gOptions);
    const double ms = bench::secondsSince(t0) * 1e3;
    double reference = 0;
    std::printf("| %s |", name.c_str());
    for (std::size_t l = 1; l < chain.size(); ++l) {
      double r = 0;
      const test::LevelError e =
          against(cube, chain[l],
                  prefilterRoughness(static_cast<int>(l), static_cast<int>(chain.size())), &r);
      reference += r;
      std::printf(" %.3f %% / %.2f %% |", 100 * e.rms, 100 * e.worst);
    }
    std::printf(" %.0f | %.0f |\n", ms, reference);
    std::fflush(stdout);
  };
  row("uniform-ish sky with a 4 degree sun 10^5 over it", analytic(kSize, true));
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"}) {
    const Image probe =
        readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    row(name, cubeOf(probe, kSize));
  }

  // Spherical harmonics.
  std::printf("\n# Spherical harmonics (3 bands) and irradiance\n\n");
  std::printf(
      "Radiance coefficients of each lat-long over its own pixels (what `probe sh` does) against "
      "the same "
      "integral through its cube map at the size it fills (the worst coefficient's difference, in "
      "%% of L00); "
      "irradiance from the 9 coefficients against the irradiance summed directly over the probe's "
      "32-texel "
      "cube map, at 384 normals: relative RMS, and the worst normal's difference against the mean "
      "irradiance. Times: ms, one run.\n\n");
  std::printf(
      "| probe | coefficients via the cube map | irradiance from SH: relative RMS | worst normal | "
      "SH ms | "
      "irradiance cube ms (32 px from 64 px) |\n|---|---:|---:|---:|---:|---:|\n");
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"}) {
    const Image probe =
        readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    auto t0 = bench::Clock::now();
    const SphericalHarmonics own = projectShLatLong(probe);
    const double shMs = bench::secondsSince(t0) * 1e3;
    const SphericalHarmonics viaCube = projectSh(cubeOf(probe, probe.width / 4));
    double worstCoefficient = 0;
    for (int i = 0; i < 9; ++i)
      for (int k = 0; k < 3; ++k)
        worstCoefficient = std::max(worstCoefficient,
                                    std::abs(viaCube.coefficients[i][k] - own.coefficients[i][k]) /
                                        std::abs(own.coefficients[0][k]));
    const Cubemap small = cubeOf(probe, 32);
    const SphericalHarmonics e = irradianceSh(projectSh(small));
    double num = 0, den = 0, mean = 0;
    std::vector<double> diffs;
    for (int f = 0; f < 6; ++f)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const Vec3 n =
              glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / 8, (y + 0.5) / 8));
          const auto want = directIrradiance(small, n), got = evaluateSh(e, n);
          const double lw = 0.2126 * want[0] + 0.7152 * want[1] + 0.0722 * want[2];
          const double lg = 0.2126 * got[0] + 0.7152 * got[1] + 0.0722 * got[2];
          num += (lg - lw) * (lg - lw), den += lw * lw, mean += lw;
          diffs.push_back(std::abs(lg - lw));
        }
    mean /= static_cast<double>(diffs.size());
    double worst = 0;
    for (double d : diffs) worst = std::max(worst, d / mean);
    const Cubemap source = cubeOf(probe, 64);
    t0 = bench::Clock::now();
    irradianceCube(source, 32);
    const double irrMs = bench::secondsSince(t0) * 1e3;
    std::printf("| %s | %.3f %% | %.2f %% | %.2f %% | %.1f | %.0f |\n", name,
                100 * worstCoefficient, 100 * std::sqrt(num / den), 100 * worst, shMs, irrMs);
    std::fflush(stdout);
  }
  // Windowing (sh.h): the irradiance from windowed coefficients against the direct sum.
  std::printf(
      "\nWindowed SH irradiance against the direct sum (the same 384 normals): relative RMS / "
      "worst normal "
      "(of the mean) / the lowest irradiance (of the mean; below 0 is ringing the direct sum never "
      "has, "
      "whose own lowest is given last).\n\n");
  std::printf("| probe | none | hann | lanczos | direct's lowest |\n|---|---|---|---|---:|\n");
  for (const char* name : {"city", "forest", "lobby", "night", "studio", "sunset"}) {
    const Image probe =
        readImage(test::sharedData() / "probes/latlong" / (std::string(name) + ".exr"));
    const Cubemap small = cubeOf(probe, 32);
    const SphericalHarmonics radiance = projectSh(small);
    std::vector<Vec3> normals;
    std::vector<double> want;
    for (int f = 0; f < 6; ++f)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const Vec3 n =
              glm::normalize(cubeDirection(static_cast<CubeFace>(f), (x + 0.5) / 8, (y + 0.5) / 8));
          const auto w = directIrradiance(small, n);
          normals.push_back(n);
          want.push_back(0.2126 * w[0] + 0.7152 * w[1] + 0.0722 * w[2]);
        }
    double mean = 0, lowestWant = 1e30;
    for (double w : want) mean += w, lowestWant = std::min(lowestWant, w);
    mean /= static_cast<double>(want.size());
    std::printf("| %s |", name);
    for (ShWindow window : {ShWindow::None, ShWindow::Hann, ShWindow::Lanczos}) {
      const SphericalHarmonics e = irradianceSh(windowSh(radiance, window));
      double num = 0, den = 0, worst = 0, lowest = 1e30;
      for (std::size_t i = 0; i < normals.size(); ++i) {
        const auto g = evaluateSh(e, normals[i]);
        const double lg = 0.2126 * g[0] + 0.7152 * g[1] + 0.0722 * g[2];
        num += (lg - want[i]) * (lg - want[i]), den += want[i] * want[i];
        worst = std::max(worst, std::abs(lg - want[i]) / mean);
        lowest = std::min(lowest, lg);
      }
      std::printf(" %.2f %% / %.2f %% / %.3f |", 100 * std::sqrt(num / den), 100 * worst,
                  lowest / mean);
    }
    std::printf(" %.3f |\n", lowestWant / mean);
    std::fflush(stdout);
  }

  // The DFG table.
  std::printf(
      "\n# The DFG table\n\nA and B at 1024 points per texel (probe's midpoint rule, and "
      "Filament's 1024 "
      "Hammersley points) against a 600 x 1200 quadrature over l, at n.v 0.05..0.95 by roughness "
      "0.3..1 (10 x "
      "8 points): the worst difference in %% of A + B; the whole 128 x 128 table's time.\n\n");
  double worstRule = 0, worstHammersley = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 8; ++j) {
      const double nv = 0.05 + 0.1 * i, r = 0.3 + 0.1 * j;
      const auto q = test::dfgQuadrature(nv, r, 600), m = dfgAt(nv, r, 1024),
                 h = dfgHammersley(nv, r, 1024);
      const double scale = q[0] + q[1];
      worstRule =
          std::max(worstRule, std::max(std::abs(m[0] - q[0]), std::abs(m[1] - q[1])) / scale);
      worstHammersley =
          std::max(worstHammersley, std::max(std::abs(h[0] - q[0]), std::abs(h[1] - q[1])) / scale);
    }
  const auto t0 = bench::Clock::now();
  dfgTable(128, 1024);
  std::printf(
      "| method | worst | 128 x 128 table ms |\n|---|---:|---:|\n| probe (midpoint rule) | %.3f %% "
      "| %.0f |\n"
      "| Hammersley, 1024 (Filament's cmgen) | %.3f %% | - |\n",
      100 * worstRule, bench::secondsSince(t0) * 1e3, 100 * worstHammersley);
  std::printf(
      "\n(roughness under 0.3 is left out of the comparison: there the 600 x 1200 grid over l "
      "itself cannot "
      "resolve the lobe; at roughness 0.02 the rule gives A + B = 1 within 1 %%, the mirror's "
      "value, dfg_test)\n");
  std::fflush(stdout);

  // The sizes the issue times: a lat-long resampled from the studio probe.
  const Image studio = readImage(test::sharedData() / "probes/latlong/studio.exr");
  const LayoutGeometry source = LayoutGeometry::of(Layout::LatLong, studio.width, studio.height);
  const Image large =
      convertLayout(Environment(studio, source), LayoutGeometry::of(Layout::LatLong, 1024, 512));
  const std::string file =
      (std::filesystem::temp_directory_path() / "prefilter_bench_1024.exr").string();
  writeImage(file, large);
  timeChain("1024 x 512", large, 256, runs, file);
  std::filesystem::remove(file);
  std::printf(
      "\nanchors (issue 13, the same job measured on this kind of machine): cmft 4.5 s "
      "single-threaded for its "
      "Phong radiance chain, cmgen 4.9 s for its five-level GGX chain; bar: 0.45 s\n");
  if (big) {
    const Image huge =
        convertLayout(Environment(studio, source), LayoutGeometry::of(Layout::LatLong, 4096, 2048));
    const std::string bigFile =
        (std::filesystem::temp_directory_path() / "prefilter_bench_4096.exr").string();
    writeImage(bigFile, huge);
    timeChain("4096 x 2048", huge, 1024, 1, bigFile);
    std::filesystem::remove(bigFile);
    std::printf("\nbar: 4 s\n");
  }
  return 0;
}
