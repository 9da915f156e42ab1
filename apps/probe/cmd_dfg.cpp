// `probe dfg`: the split-sum DFG table (lighting/dfg.h states the integral and the layout).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "probe/layout/ktx2.h"
#include "probe/layout/probe_file.h"
#include "probe/lighting/dfg.h"

namespace probe::cli {
namespace {

struct DfgCliOptions {
  std::string output;
  int size = 128;
  int samples = 1024;
  int threads = 0;
  bool float32 = false;
  bool quiet = false;
};

int runDfg(const DfgCliOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const std::string ext = lowerExtension(o.output);
  if (ext != ".exr" && ext != ".ktx2")
    throw Error(
        o.output,
        "the DFG table is written as OpenEXR (.exr, float RGB: R = A, G = B) or KTX2 (.ktx2, RG16F "
        "or with --float RG32F)");
  const Image table = dfgTable(o.size, o.samples, o.threads);
  if (ext == ".ktx2") {
    Ktx2Options options;
    options.float32 = o.float32;
    char key[160];
    std::snprintf(key, sizeof key,
                  "R = A, G = B (F0 A + B); column n.v = (i + 0.5) / %d, row (top first) roughness "
                  "(j + 0.5) / %d; "
                  "single scattering, %d points",
                  o.size, o.size, o.samples);
    options.keyValues = {{"probe.dfg", key}};
    writeKtx2Table(o.output, table, options);
  } else {
    WriteOptions write;
    write.exrPixelType = PixelType::Float;
    writeImage(o.output, table, write, o.threads);
  }
  if (o.quiet) return 0;
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("DFG table -> %s (%d x %d, %s) in %.0f ms\n", o.output.c_str(), o.size, o.size,
              ext == ".exr" ? "float" : (o.float32 ? "RG32F" : "RG16F"), ms);
  std::printf(
      "  layout     column i: n.v = (i + 0.5) / %d; row j (top first): perceptual roughness (j + "
      "0.5) / %d, "
      "alpha = roughness^2\n",
      o.size, o.size);
  std::printf(
      "  channels   R = A, G = B: the split sum's specular is prefiltered LD x (F0 A + B)\n");
  std::printf(
      "  model      GGX D, Smith height-correlated visibility, Schlick Fresnel; single scattering "
      "(no "
      "multiple-bounce energy added); %d points per texel\n",
      o.samples);
  return 0;
}

}  // namespace

Command addDfgCommand(CLI::App& app) {
  auto o = std::make_shared<DfgCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "dfg", "The split-sum DFG table (scale A and bias B of F0 per n.v and roughness)");
  cmd->add_option("-o,--output", o->output, "output table (.exr, or .ktx2: RG16F)")->required();
  cmd->add_flag("--float", o->float32, ".ktx2: RG32F instead of RG16F");
  cmd->add_option("--size", o->size, "table size (n.v by roughness)")
      ->capture_default_str()
      ->check(CLI::Range(2, 4096));
  cmd->add_option("--samples", o->samples, "integration points per texel")
      ->capture_default_str()
      ->check(CLI::Range(16, 1 << 20));
  cmd->add_option("--threads", o->threads, "worker threads (0: all cores)")->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "print nothing on success");
  return [o] { return runDfg(*o); };
}

}  // namespace probe::cli
