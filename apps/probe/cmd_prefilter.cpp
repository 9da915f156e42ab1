// `probe prefilter`: a probe of any layout into a GGX-prefiltered specular cube map (KTX2, one
// mip level per roughness; lighting/prefilter.h and docs/ibl.md state the convention).
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "probe/core/error.h"
#include "probe/layout/convert.h"
#include "probe/layout/ktx2.h"
#include "probe/layout/probe_file.h"
#include "probe/lighting/prefilter.h"
#include "probe/lighting/sh.h"
#include "probe_input_option.h"
#include "probe_sh.h"

namespace probe::cli {
namespace {

struct PrefilterCliOptions {
  std::string input;
  std::string output;
  int levels = 0;
  int size = 0;
  double tolerance = PrefilterOptions{}.tolerance;
  bool float32 = false;
  bool irradiance = false;
  int threads = 0;
  bool quiet = false;
  ProbeInputOption in;
};

bool powerOfTwo(int n) { return n > 0 && std::has_single_bit(static_cast<unsigned>(n)); }

// The largest power of two not above n (at least 1).
int powerOfTwoBelow(int n) {
  return static_cast<int>(std::bit_floor(static_cast<unsigned>(std::max(n, 1))));
}

std::string roughnessList(const std::vector<double>& roughness) {
  std::string out;
  for (double r : roughness) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", r);
    if (!out.empty()) out += ",";
    out += text;
  }
  return out;
}

// --irradiance: the diffuse cube map E(n) / pi, summed directly over the probe's cube map at up to
// 64-texel faces (the cosine lobe is wide: finer source texels change E by under 0.1 %).
int runIrradiance(const PrefilterCliOptions& o, const LoadedProbe& probe, int natural,
                  const std::string& shKey, std::chrono::steady_clock::time_point start) {
  using Clock = std::chrono::steady_clock;
  const int size = o.size ? o.size : 32;
  const int sourceSize = std::min(64, powerOfTwoBelow(natural));
  const Cubemap source = convertToCubemap(probe.environment(), sourceSize, {}, nullptr, o.threads);
  const Cubemap diffuse = irradianceCube(source, size, o.threads);
  Ktx2Options write;
  write.float32 = o.float32;
  write.keyValues = {{"probe.irradiance",
                      "E(n) / pi: the radiance a white Lambertian surface of normal n reflects "
                      "(probe docs/ibl.md)"},
                     {"probe.sh", shKey}};
  writeKtx2Levels(o.output, {diffuse}, write);
  if (o.quiet) return 0;
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  std::printf("%s (%s; %s) -> %s (irradiance E / pi, %d px faces, %s) in %.0f ms\n",
              o.input.c_str(), probe.describe().c_str(), probe.reason.c_str(), o.output.c_str(),
              size, o.float32 ? "RGBA32F" : "RGBA16F", ms);
  if (!probe.ballModel.empty()) std::printf("  mirror ball: %s\n", probe.ballModel.c_str());
  std::printf(
      "  method     E(n) summed directly over the probe's %d-texel cube map (every texel, "
      "cosine-weighted); "
      "spherical harmonics in the KTX2 key probe.sh\n",
      sourceSize);
  return 0;
}

int runPrefilter(const PrefilterCliOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  // Checked before anything is read.
  const std::string ext = lowerExtension(o.output);
  if (ext != ".ktx2")
    throw Error(o.output, "the prefiltered chain is written as a KTX2 cube map (.ktx2)");
  if (o.size && (!powerOfTwo(o.size) || o.size > 8192) && !o.irradiance)
    throw Error("--size " + std::to_string(o.size) +
                ": the face size is a power of two up to 8192");
  if (o.irradiance && (o.size < 0 || o.size > 256))
    throw Error("--size " + std::to_string(o.size) +
                ": an irradiance cube map's faces are 1 to 256 texels");
  if (o.irradiance && o.levels > 1)
    throw Error("--levels is for the specular chain; an irradiance cube map has one level");
  if (!(o.tolerance > 0.01 && o.tolerance <= 1))
    throw Error("--tolerance " + numberText(o.tolerance) + ": from 0.01 to 1");
  const ProbeLoadOptions load = o.in.options();

  const LoadedProbe probe = o.in.load(o.input, load, o.threads);
  const auto loaded = Clock::now();
  const int natural = probe.defaultFaceSize();
  const SphericalHarmonics radianceSh = probeSh(probe, 3, o.threads);
  const std::string shKey = shJson(radianceSh, irradianceSh(radianceSh));
  if (o.irradiance) return runIrradiance(o, probe, natural, shKey, start);
  const int size = o.size ? o.size : powerOfTwoBelow(natural);
  const int most = static_cast<int>(std::log2(size)) + 1;
  if (o.levels > most)
    throw Error("--levels " + std::to_string(o.levels) + ": " + std::to_string(size) +
                "-texel faces have at most " + std::to_string(most) + " levels");
  const auto harmonics = Clock::now();
  ConvertOptions convert;
  convert.invalid = load.invalid;
  const Cubemap cube = convertToCubemap(probe.environment(), size, convert, nullptr, o.threads);
  const auto converted = Clock::now();

  PrefilterOptions options;
  options.levels = o.levels;
  options.tolerance = o.tolerance;
  PrefilterReport report;
  const std::vector<Cubemap> chain = prefilterGgx(cube, options, &report, o.threads);
  const auto filtered = Clock::now();

  std::vector<double> roughness;
  for (const auto& l : report.levels) roughness.push_back(l.roughness);
  Ktx2Options write;
  write.float32 = o.float32;
  write.keyValues = {
      {"probe.roughness", roughnessList(roughness)},
      {"probe.prefilter", "GGX split-sum LD, n = v = r, alpha = roughness^2 (probe docs/ibl.md)"},
      {"probe.sh", shKey}};
  const WriteReport written = writeKtx2Levels(o.output, chain, write);
  const auto end = Clock::now();
  if (o.quiet) return 0;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  std::printf(
      "%s (%s; %s) -> %s (GGX prefiltered: %zu levels, %d px faces at level 0, %s) in %.0f ms\n",
      o.input.c_str(), probe.describe().c_str(), probe.reason.c_str(), o.output.c_str(),
      chain.size(), size, o.float32 ? "RGBA32F" : "RGBA16F", ms(start, end));
  if (!probe.ballModel.empty()) std::printf("  mirror ball: %s\n", probe.ballModel.c_str());
  if (probe.transfer.decoded || probe.transfer.requested)
    std::printf("  input      %s\n", probe.transfer.describe().c_str());
  std::printf("  face size  %d%s\n", size,
              o.size ? " (given)"
                     : (" (the largest power of two the source fills: it fills " +
                        std::to_string(natural) + ")")
                           .c_str());
  for (std::size_t l = 0; l < report.levels.size(); ++l) {
    const PrefilterLevelReport& r = report.levels[l];
    if (l == 0)
      std::printf("  level 0    %4d px  roughness 0      the probe itself%s  %6.1f ms\n", r.size,
                  report.levels.size() > 1 ? " (and the group pyramid)" : "                       ",
                  r.milliseconds);
    else
      std::printf(
          "  level %-4zu %4d px  roughness %-6.4g alpha %-7.4g %6.0f groups per texel  %6.1f ms\n",
          l, r.size, r.roughness, r.roughness * r.roughness, r.groupsPerTexel, r.milliseconds);
  }
  std::printf(
      "  times      read %.0f ms, SH %.0f ms, to a cube map %.0f ms, prefilter %.0f ms, write %.0f "
      "ms\n",
      ms(start, loaded), ms(loaded, harmonics), ms(harmonics, converted), ms(converted, filtered),
      ms(filtered, end));
  std::printf(
      "  convention level i of N: roughness i / (N - 1), alpha = roughness^2; LD(R) = sum L D(h) "
      "(n.l) / sum "
      "D(h) (n.l), n = v = R (KTX2 key probe.roughness)\n");
  if (written.clampedSamples)
    std::printf(
        "  %llu samples beyond half's range were written as +-65504 (use --float to keep them)\n",
        static_cast<unsigned long long>(written.clampedSamples));
  return 0;
}

}  // namespace

Command addPrefilterCommand(CLI::App& app) {
  auto o = std::make_shared<PrefilterCliOptions>();
  CLI::App* cmd = app.add_subcommand("prefilter",
                                     "GGX-prefiltered specular cube map for image-based lighting: "
                                     "a KTX2 mip chain whose level i of N "
                                     "holds roughness i / (N - 1)");
  cmd->add_option("probe", o->input, "the probe, any layout probe convert reads")->required();
  cmd->add_option("-o,--output", o->output, "output KTX2 cube map (.ktx2)")->required();
  cmd->add_option("--levels", o->levels, "mip levels, roughness 0 to 1 (default: down to 1 x 1)")
      ->check(CLI::Range(1, 14));
  cmd->add_option("--size", o->size,
                  "level 0 face size, a power of two (default: the largest the source fills)");
  cmd->add_option("--tolerance", o->tolerance,
                  "accuracy: a texel group is summed whole while its size is under this share of "
                  "its distance "
                  "from the lobe")
      ->capture_default_str();
  cmd->add_flag("--float", o->float32, "32-bit float output instead of half");
  cmd->add_flag("--irradiance", o->irradiance,
                "write the diffuse irradiance cube map E(n) / pi instead (one level, 32-texel "
                "faces unless --size)");
  cmd->add_option("--threads", o->threads, "worker threads (0: all cores)")->capture_default_str();
  o->in.add(*cmd);
  cmd->add_flag("-q,--quiet", o->quiet, "print nothing on success");
  return [o] { return runPrefilter(*o); };
}

}  // namespace probe::cli
