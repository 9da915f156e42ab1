// `probe sh`: the spherical harmonics of a probe's radiance and of its irradiance
// (lighting/sh.h states the basis and the convolution), as text or JSON.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "probe/core/error.h"
#include "probe/layout/probe_file.h"
#include "probe/lighting/sh.h"
#include "probe_input_option.h"
#include "probe_sh.h"

namespace probe::cli {
namespace {

struct ShCliOptions {
  std::string input;
  int bands = 3;
  std::string window = "none";
  bool json = false;
  int threads = 0;
  ProbeInputOption in;
};

const char* kNames[9] = {"(0, 0)  0.282095",
                         "(1,-1)  0.488603 y",
                         "(1, 0)  0.488603 z",
                         "(1, 1)  0.488603 x",
                         "(2,-2)  1.092548 xy",
                         "(2,-1)  1.092548 yz",
                         "(2, 0)  0.315392 (3z^2 - 1)",
                         "(2, 1)  1.092548 xz",
                         "(2, 2)  0.546274 (x^2 - y^2)"};

int runSh(const ShCliOptions& o) {
  if (o.bands < 1 || o.bands > 3) throw Error("--bands " + std::to_string(o.bands) + ": 1, 2 or 3");
  const auto window = parseShWindow(o.window);
  if (!window) throw Error("--window " + o.window + ": none, hann or lanczos");
  const ProbeLoadOptions load = o.in.options();
  const LoadedProbe probe = o.in.load(o.input, load, o.threads);
  std::string how;
  const SphericalHarmonics radiance = windowSh(probeSh(probe, o.bands, o.threads, &how), *window);
  const SphericalHarmonics irradiance = irradianceSh(radiance);
  if (o.json) {
    std::printf("%s\n", shJson(radiance, irradiance).c_str());
    return 0;
  }
  std::printf("%s (%s): spherical harmonics, %d bands, integrated %s\n", o.input.c_str(),
              probe.describe().c_str(), o.bands, how.c_str());
  if (!probe.ballModel.empty()) std::printf("  mirror ball: %s\n", probe.ballModel.c_str());
  if (*window != ShWindow::None)
    std::printf(
        "  window     %s: band 1 x %.4g, band 2 x %.4g (against ringing; both columns windowed)\n",
        std::string(shWindowName(*window)).c_str(), shWindowFactor(*window, 1, o.bands),
        shWindowFactor(*window, 2, o.bands));
  std::printf(
      "  basis      real SH of the direction (x, y, z), +Y up, forward -Z; orthonormal on the "
      "sphere\n");
  std::printf(
      "  radiance   L(d) ~ sum L_lm Y_lm(d);  irradiance E(n) ~ sum E_lm Y_lm(n), E_lm = A_l L_lm, "
      "A = pi, "
      "2 pi / 3, pi / 4 (a white Lambertian surface reflects E / pi)\n");
  std::printf("  %-30s %-40s %s\n", "(l, m)  Y_lm", "radiance L_lm (r, g, b)",
              "irradiance E_lm (r, g, b)");
  for (std::size_t i = 0; i < radiance.coefficients.size(); ++i) {
    const auto& l = radiance.coefficients[i];
    const auto& e = irradiance.coefficients[i];
    char a[64], b[64];
    std::snprintf(a, sizeof a, "%.6g, %.6g, %.6g", l[0], l[1], l[2]);
    std::snprintf(b, sizeof b, "%.6g, %.6g, %.6g", e[0], e[1], e[2]);
    std::printf("  %-30s %-40s %s\n", kNames[i], a, b);
  }
  return 0;
}

}  // namespace

Command addShCommand(CLI::App& app) {
  auto o = std::make_shared<ShCliOptions>();
  CLI::App* cmd = app.add_subcommand("sh",
                                     "Spherical harmonics of a probe's radiance and irradiance "
                                     "(real SH, +Y up, forward -Z; docs/ibl.md)");
  cmd->add_option("probe", o->input, "the probe, any layout probe convert reads")->required();
  cmd->add_option("--bands", o->bands, "SH bands: 1, 2 or 3 (9 coefficients)")
      ->capture_default_str();
  cmd->add_option("--window", o->window,
                  "none, hann or lanczos: band factors against ringing (docs/ibl.md)")
      ->capture_default_str();
  cmd->add_flag("--json", o->json,
                "print {\"bands\": 3, \"radiance\": [[r,g,b], ...], \"irradiance\": [...]}");
  cmd->add_option("--threads", o->threads, "worker threads (0: all cores)")->capture_default_str();
  o->in.add(*cmd);
  return [o] { return runSh(*o); };
}

}  // namespace probe::cli
