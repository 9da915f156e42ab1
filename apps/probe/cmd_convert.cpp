// `probe convert`: a probe from one layout to another (lat-long, angular map, mirror ball,
// crosses, OpenEXR cube, strip, six faces, KTX2 cube map).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "ball_option.h"
#include "commands.h"
#include "number_list.h"
#include "probe/ball/ball_camera.h"
#include "probe/core/error.h"
#include "probe/layout/probe_file.h"
#include "probe/layout/views.h"
#include "quiet_stderr.h"
#include "read_limits_option.h"
#include "transfer_option.h"

namespace probe::cli {
namespace {

struct ConvertCliOptions {
  std::vector<std::string> inputs;
  std::string views;  // --views: one yaw per input, degrees
  double viewMask = BallViewOptions{}.maskDegrees;
  std::string output;
  std::string from = "auto";
  std::string to;
  int size = 0;
  bool float32 = false;
  bool mips = false;
  std::string rotate;
  BallOption ball;
  std::string invalid = "clamp";
  std::string compression = "zip";
  int threads = 0;
  double filterAbove = ConvertOptions{}.supersampleAbove;
  bool quiet = false;
  ReadLimitOptions read;
  InputTransferOption transfer;
};

std::optional<ProbeFormat> formatOption(const std::string& option, const std::string& name) {
  if (name.empty() || name == "auto") return std::nullopt;
  if (auto format = parseProbeFormat(name)) return format;
  throw Error(option + " " + name + ": use " + probeFormatChoices());
}

int runViews(const ConvertCliOptions& o, const ProbeLoadOptions& load, const ProbeSaveOptions& save,
             std::chrono::steady_clock::time_point start);

// "latlong, 1024 x 512, RGBA16F": what was written.
std::string describeSaved(const SavedProbe& saved, bool float32) {
  std::string what = probeFormatName(saved.format);
  if (saved.faceSize) what += ", " + std::to_string(saved.faceSize) + " px faces";
  if (layoutOf(saved.format))
    what += ", " + std::to_string(saved.width) + " x " + std::to_string(saved.height);
  what += float32 ? ", RGBA32F" : ", RGBA16F";
  if (saved.levels > 1) what += ", " + std::to_string(saved.levels) + " mip levels";
  return what;
}

int runConvert(const ConvertCliOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  if (o.inputs.size() == 1 && !o.views.empty())
    throw Error("--views is for two or more photos of a ball (one yaw each)");
  ProbeLoadOptions load;
  load.format = formatOption("--from", o.from);
  load.limits = o.read.limits();
  load.transfer = o.transfer.spec();
  if (o.invalid == "keep") load.invalid = InvalidPixels::Keep;
  o.ball.apply(load);  // checked before anything is read or written
  ProbeSaveOptions save;
  save.format = formatOption("--to", o.to);
  // Refuse a bad output before reading anything. Several ball photos merge into a lat-long,
  // which an .exr output then holds unless --to says otherwise.
  save.format =
      outputFormatFor(o.output, save.format,
                      o.inputs.size() > 1 ? std::optional(ProbeFormat::LatLong) : std::nullopt);
  if (o.size) save.size = o.size;
  save.float32 = o.float32;
  save.mipmaps = o.mips;
  if (o.mips && save.format != ProbeFormat::Ktx2) throw Error("--mips is for KTX2 output");
  save.exrCompression = o.compression;
  save.convert.invalid = load.invalid;
  save.convert.supersampleAbove = o.filterAbove;
  if (!o.rotate.empty()) {
    const std::vector<double> r = parseNumberList("--rotate", o.rotate, "90,0,0", 3);
    save.convert.rotation = Rotation::fromYawPitchRoll(r[0], r[1], r[2]);
  }

  const bool ballOut = save.format == ProbeFormat::MirrorBall;
  if (ballOut) save.ballDistance = o.ball.distance;
  if (o.inputs.size() > 1) return runViews(o, load, save, start);
  const std::string& input = o.inputs.front();
  LoadedProbe probe = [&] {
    QuietStderr silence;
    return loadProbe(input, load, o.threads);
  }();
  auto* ballSource = std::get_if<LayoutImageProbe>(&probe.source);
  if (ballSource && ballSource->geometry.layout != Layout::MirrorBall) ballSource = nullptr;
  if (!ballSource && !ballOut && (o.ball.distanceGiven || o.ball.reflectanceGiven))
    throw Error(
        input,
        "--ball-distance and --ball-reflectance are for mirror balls (--from or --to mirrorball)");
  const SavedProbe saved = saveProbe(probe, o.output, save, o.threads);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (o.quiet) return 0;

  const std::string what = describeSaved(saved, o.float32);
  std::printf("%s (%s; %s) -> %s (%s) in %.0f ms\n", input.c_str(), probe.describe().c_str(),
              probe.reason.c_str(), o.output.c_str(), what.c_str(), ms);
  if (!probe.ballModel.empty()) std::printf("  mirror ball: %s\n", probe.ballModel.c_str());
  if (ballOut) {
    const std::string model =
        o.ball.distance != 0
            ? "perspective, camera at " + numberText(o.ball.distance) + " ball diameters"
            : "orthographic";
    std::printf("  mirror ball out: %s\n", model.c_str());
  }
  if (probe.transfer.decoded || probe.transfer.requested)
    std::printf("  input      %s\n", probe.transfer.describe().c_str());
  if (saved.ldrTransfer)
    std::printf("  output     8-bit codes encoded as %s\n", saved.ldrTransfer->describe().c_str());
  const ConvertReport& r = saved.report;
  if (r.targetTexels && r.supersampledTexels)
    std::printf("  filtered %.1f%% of the texels over their source area (up to %d x %d samples)\n",
                100.0 * r.supersampledTexels / r.targetTexels, r.maxSamplesPerAxisUsed,
                r.maxSamplesPerAxisUsed);
  const ConvertReport& in = probe.report;
  if (in.negativeSamples || in.nanSamples || in.infSamples)
    std::printf("  input had %llu negative, %llu NaN, %llu Inf samples: %s\n",
                static_cast<unsigned long long>(in.negativeSamples),
                static_cast<unsigned long long>(in.nanSamples),
                static_cast<unsigned long long>(in.infSamples),
                load.invalid == InvalidPixels::Keep
                    ? "negatives kept, NaN set to 0, Inf to the largest value"
                    : "negatives and NaN set to 0, Inf to the largest value");
  if (r.clampedSolidAngle > 0)
    std::printf(
        "  mirror ball: %.1f%% of the sphere (%.2f sr) lies within %.0f degrees of straight back, "
        "where "
        "the ball's rim is too thin to trust; taken from the ring at %.0f degrees\n",
        100 * r.clampedSolidAngle / (4 * std::numbers::pi), r.clampedSolidAngle,
        180 - save.convert.mirrorBallMaxAngleDegrees, save.convert.mirrorBallMaxAngleDegrees);
  if (saved.clampedSamples)
    std::printf(
        "  %llu samples beyond half's range were written as +-65504 (use --float to keep them)\n",
        static_cast<unsigned long long>(saved.clampedSamples));
  return 0;
}

// Two or more photos of a mirror ball, each with its yaw, merged into one lat-long
// (layout/views.h) and written as the output asks.
int runViews(const ConvertCliOptions& o, const ProbeLoadOptions& load, const ProbeSaveOptions& save,
             std::chrono::steady_clock::time_point start) {
  const std::size_t n = o.inputs.size();
  std::vector<double> yaws;
  if (!o.views.empty()) {
    yaws = parseNumberList("--views", o.views, "0,90", static_cast<int>(n));
    for (double y : yaws)
      if (!std::isfinite(y))
        throw Error("--views " + o.views + ": yaws are finite numbers of degrees");
  }
  if (!(o.viewMask >= 0 && o.viewMask <= 90))
    throw Error("--view-mask " + numberText(o.viewMask) +
                ": the photographer's mask is 0 to 90 degrees wide");
  std::vector<LoadedProbe> probes;
  std::vector<std::string> models;
  for (const std::string& input : o.inputs) {
    LoadedProbe probe = [&] {
      QuietStderr silence;
      return loadProbe(input, load, o.threads);
    }();
    auto* ball = std::get_if<LayoutImageProbe>(&probe.source);
    if (!ball || ball->geometry.layout != Layout::MirrorBall)
      throw Error(input, "is a " + probe.describe() +
                             "; several inputs are photos of one mirror ball (--from mirrorball)");
    models.push_back(probe.ballModel);
    probes.push_back(std::move(probe));
  }
  std::vector<Environment> views;
  int face = 8;
  for (const LoadedProbe& p : probes) {
    views.push_back(p.environment());
    face = std::max(face, p.defaultFaceSize());
  }
  // The lat-long the views fill (the best view's resolution), or the size asked for a lat-long.
  const bool toLatLong = save.format == ProbeFormat::LatLong;
  const int width =
      toLatLong && save.size ? *save.size : layoutSizeForFace(Layout::LatLong, face)[0];
  BallViewOptions options;
  options.maskDegrees = o.viewMask;
  options.convert = save.convert;
  options.convert.rotation = Rotation{};
  BallViewReport report;
  LoadedProbe merged;
  merged.format = ProbeFormat::LatLong;
  merged.reason = "merged from " + std::to_string(n) + " views";
  merged.source = LayoutImageProbe{
      mergeBallViews(views, yaws, width, options, &report, o.threads),
      LayoutGeometry::of(Layout::LatLong, width + width % 2, (width + width % 2) / 2)};
  merged.transfer = probes.front().transfer;
  ProbeSaveOptions mergedSave = save;
  if (toLatLong) mergedSave.size = width + width % 2;
  const SavedProbe saved = saveProbe(merged, o.output, mergedSave, o.threads);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (o.quiet) return 0;
  std::printf("%zu views of a mirror ball -> %s (%s) in %.0f ms\n", n, o.output.c_str(),
              describeSaved(saved, o.float32).c_str(), ms);
  for (std::size_t v = 0; v < n; ++v) {
    char yaw[200];
    if (v == 0)
      std::snprintf(yaw, sizeof yaw, "yaw %.2f (%s)", report.yawDegrees[v],
                    yaws.empty() ? "the reference" : "given");
    else if (yaws.empty())
      std::snprintf(yaw, sizeof yaw,
                    "yaw %.2f, pitch %.2f, roll %.2f (estimated; correlation %.3f)",
                    report.yawDegrees[v], report.pitchDegrees[v], report.rollDegrees[v],
                    report.correlation[v]);
    else
      std::snprintf(yaw, sizeof yaw,
                    "yaw %.2f, pitch %.2f, roll %.2f (yaw given %g, refined; correlation %.3f)",
                    report.yawDegrees[v], report.pitchDegrees[v], report.rollDegrees[v], yaws[v],
                    report.correlation[v]);
    std::printf("  view %zu   %s (%s): %s; %.0f%% of the merge's weight\n", v + 1,
                o.inputs[v].c_str(), probes[v].describe().c_str(), yaw,
                100 * report.weightShare[v]);
    std::printf("             mirror ball: %s\n", models[v].c_str());
  }
  std::printf(
      "  merge      each direction from the views that see it best (weight cos^2 of half its angle "
      "from "
      "the view's centre, to the power %g); within %g degrees of the photographer (the centre, and "
      "the arc "
      "%g degrees below it for body and tripod) left to the others, feathered over %g degrees%s\n",
      options.sharpness, options.maskDegrees, options.maskDownDegrees, options.featherDegrees,
      report.unmaskedOnly > 0 ? "" : "; every direction had an unmasked view");
  if (report.unmaskedOnly > 0)
    std::printf(
        "  warning    %.1f%% of the sphere is in every view's cone (views too close together): "
        "taken "
        "unmasked\n",
        100 * report.unmaskedOnly);
  if (saved.clampedSamples)
    std::printf(
        "  %llu samples beyond half's range were written as +-65504 (use --float to keep them)\n",
        static_cast<unsigned long long>(saved.clampedSamples));
  return 0;
}

}  // namespace

Command addConvertCommand(CLI::App& app) {
  auto o = std::make_shared<ConvertCliOptions>();
  CLI::App* sub = app.add_subcommand("convert",
                                     "Convert a probe between layouts: latlong, angular, "
                                     "mirrorball, vcross, hcross, cube (OpenEXR envmap), "
                                     "hstrip, faces (six files) and ktx2 (RGBA16F cube map)");
  sub->add_option("inputs", o->inputs,
                  "Probe image, a faces pattern (sky_{face}.exr) or a .ktx2 cube map; or two or "
                  "more photos of "
                  "a mirror ball from different directions, merged into one environment")
      ->required();
  sub->add_option(
      "--views", o->views,
      "Several ball photos: each one's yaw in degrees about +Y, as --rotate has it (0,90); refined "
      "from the images. Default: estimated from the images, the first at 0");
  sub->add_option(
         "--view-mask", o->viewMask,
         "Several ball photos: how far round each photo's photographer (the camera at the centre, "
         "the body and tripod below it), in degrees, is taken from the other photos")
      ->capture_default_str();
  sub->add_option("-o,--output", o->output, "Output file, or a faces pattern holding {face}")
      ->required();
  sub->add_option("--from", o->from,
                  "Input layout (auto: from the file name, the aspect ratio and the content)")
      ->capture_default_str();
  sub->add_option("--to", o->to,
                  "Output layout (default from the output: .ktx2 -> ktx2, {face} -> faces)");
  sub->add_option("--size", o->size,
                  "Face edge for cube outputs, width for latlong, diameter for angular/mirrorball "
                  "(default: what the source's resolution fills)")
      ->check(CLI::Range(2, 16384));
  sub->add_flag("--float", o->float32, "32-bit float output instead of half");
  sub->add_flag("--mips", o->mips, "KTX2: write the whole mip chain, filtered over solid angle");
  sub->add_option("--rotate", o->rotate, "Rotate the environment: yaw,pitch,roll in degrees");
  o->ball.add(*sub, true);
  sub->add_option("--invalid", o->invalid,
                  "Negative input pixels: clamp (to 0) or keep; NaN/Inf are always replaced")
      ->capture_default_str()
      ->check(CLI::IsMember({"clamp", "keep"}));
  sub->add_option("--compression", o->compression, "OpenEXR compression")->capture_default_str();
  sub->add_option("--filter-above", o->filterAbove,
                  "Filter target texels spanning more than this many source texels (1: wherever "
                  "the target is coarser)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 16.0));
  sub->add_option("--threads", o->threads,
                  "Worker threads (0: all cores; the result does not depend on it)")
      ->capture_default_str();
  sub->add_flag("-q,--quiet", o->quiet, "Print nothing on success");
  o->transfer.add(*sub);
  o->read.add(*sub);
  return [o] { return runConvert(*o); };
}

}  // namespace probe::cli
