// `probe assemble`: bracketed LDR photos to one scene-linear HDR radiance map.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "progress.h"
#include "quiet_stderr.h"
#include "read_limits_option.h"
#include "probe/assemble/assemble.h"
#include "probe/core/error.h"
#include "probe/core/exposure.h"
#include "probe/core/image_io.h"

namespace probe::cli {
namespace {

struct AssembleCliOptions {
  std::vector<std::string> images;
  std::string list;
  std::string times;
  std::string output;
  std::string response = "debevec";
  double lambda = DebevecOptions{}.lambda;
  std::string saveResponse;
  std::string plotResponse;
  bool align = false;
  bool alignCrop = false;
  bool noTimeCheck = false;
  bool fullFloat = false;
  std::string compression = "piz";
  int threads = 0;
  bool quiet = false;
  ReadLimitOptions read;
};

std::string join(const std::vector<int>& values) {
  std::string out;
  for (int v : values) out += (out.empty() ? "" : ", ") + std::to_string(v);
  return out;
}

int runAssemble(const AssembleCliOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  if (!o.list.empty() && !o.images.empty())
    throw Error("give the images either on the command line or in --list, not both");
  if (!o.list.empty() && !o.times.empty())
    throw Error("--times and --list both give exposure times: use one");

  std::vector<std::filesystem::path> files(o.images.begin(), o.images.end());
  const std::vector<double> seconds = o.times.empty() ? std::vector<double>{} : parseTimes(o.times);
  const std::filesystem::path out = o.output;
  {
    // Refuse an output format before the work, not after it.
    const std::string ext = out.extension().string();
    if (ext != ".exr" && ext != ".hdr" && ext != ".tif" && ext != ".tiff")
      throw Error(out, "a radiance map is written as .exr, .hdr or .tif");
  }

  AssembleOptions options;
  options.threads = o.threads;
  options.align = o.align || o.alignCrop;
  options.alignCrop = o.alignCrop;
  options.checkTimes = !o.noTimeCheck;
  options.debevec.lambda = o.lambda;
  if (o.response == "debevec") {
    options.method = ResponseMethod::Debevec;
  } else if (o.response == "robertson") {
    options.method = ResponseMethod::Robertson;
  } else if (o.response == "linear") {
    options.method = ResponseMethod::Linear;
  } else {
    options.method = ResponseMethod::File;
    options.responseFile = o.response;
  }

  Progress progress(4, o.quiet);
  progress.step("reading the images");
  Bracket bracket = [&] {
    QuietStderr silence;
    const ReadLimits limits = o.read.limits();
    return o.list.empty() ? loadBracket(files, seconds, limits, o.threads)
                          : loadBracketFromList(o.list, limits, o.threads);
  }();
  progress.step(options.align ? "aligning, recovering the response" : "recovering the response");
  const AssembleResult result = assemble(bracket, options);
  progress.step("writing " + out.string());
  WriteOptions write;
  write.exrPixelType = o.fullFloat ? PixelType::Float : PixelType::Half;
  write.exrCompression = o.compression;
  Image radiance = result.radiance;
  radiance.attributes.set("probe:response", result.curve.method);
  radiance.attributes.set("probe:exposureSource", bracket.exposureSource);
  const WriteReport report = writeImage(out, radiance, write);
  if (!o.saveResponse.empty()) saveResponseCsv(o.saveResponse, result.curve);
  if (!o.plotResponse.empty()) plotResponseSvg(o.plotResponse, result.curve);
  progress.done();

  if (result.response.implausibleFit())
    std::fprintf(stderr,
                 "probe: warning: the response fit's residual is %.0f times the noise, more than "
                 "any camera gives: likely wrong exposure times, a scene that moved between "
                 "frames%s\n",
                 result.response.residualOverNoise(),
                 options.align ? " or frames the alignment could not register"
                         : " or misaligned frames (try --align)");
  if (!o.quiet) {
    std::printf("assembled %zu images (%d x %d, %d-bit, exposures from %s) -> %s\n",
                bracket.size(), bracket.width(), bracket.height(), bracket.bits(),
                bracket.exposureSource.c_str(), out.string().c_str());
    std::printf("  levels     black %s; saturation %s\n", join(result.levels.black).c_str(),
                join(result.levels.saturation).c_str());
    const ResponseReport& r = result.response;
    if (options.method == ResponseMethod::Debevec) {
      std::string costs;
      for (double c : r.finalCost) {
        char buffer[32];
        std::snprintf(buffer, sizeof buffer, "%s%.4g", costs.empty() ? "" : ", ", c);
        costs += buffer;
      }
      std::printf("  response   Debevec-Malik on Ceres: %d knots per channel (%d code%s each), "
                  "%d samples, lambda %g; final cost %s; iterations %s; monotone after %s "
                  "solve(s); %.0f ms\n",
                  r.knots, r.codesPerKnot, r.codesPerKnot == 1 ? "" : "s", r.samples, r.lambda,
                  costs.c_str(), join(r.iterations).c_str(), join(r.monotonePasses).c_str(),
                  1e3 * r.seconds);
      std::string residuals, noise;
      for (std::size_t c = 0; c < r.residualCodes.size(); ++c) {
        char buffer[64];
        std::snprintf(buffer, sizeof buffer, "%s%.2f", c ? ", " : "", r.residualCodes[c]);
        residuals += buffer;
        std::snprintf(buffer, sizeof buffer, "%s%.2f", c ? ", " : "", r.noiseCodes[c]);
        noise += buffer;
      }
      std::printf("  fit        residual per sample %s code levels RMS (noise of a sample %s; "
                  "%.1fx)\n",
                  residuals.c_str(), noise.c_str(), r.residualOverNoise());
    } else if (options.method == ResponseMethod::Robertson) {
      std::printf("  response   Robertson: %d samples; iterations %s; %.0f ms\n", r.samples,
                  join(r.iterations).c_str(), 1e3 * r.seconds);
    } else {
      std::printf("  response   %s\n", result.curve.method.c_str());
    }
    if (options.align) {
      // One line per frame: the motion that brings it onto the reference, at the frame's centre.
      const std::vector<std::size_t> order = bracket.byExposure();
      std::printf("  align      reference %s (the middle exposure); frames resampled bicubically on "
                  "their codes; each pixel merged from the frames that cover it\n",
                  bracket.files[order[order.size() / 2]].filename().string().c_str());
      for (std::size_t j = 0; j < result.registration.size(); ++j) {
        const FrameRegistration& frame = result.registration[j];
        std::printf("  frame      %s shift %.2f,%.2f px, rotation %.3f deg, scale %.4f, %s%s\n",
                    bracket.files[j].filename().string().c_str(), frame.shiftX, frame.shiftY,
                    frame.rotationDegrees, frame.scale, motionModelName(frame.model),
                    frame.measured ? "" : " (kept its neighbour's: too little structure to measure)");
      }
      if (options.alignCrop)
        std::printf("  crop       %d x %d at %d,%d: the area every frame covers\n", result.crop.width,
                    result.crop.height, result.crop.x, result.crop.y);
    }
    if (options.checkTimes) {
      std::size_t judged = 0;
      for (const ExposurePair& p : result.timeCheck.pairs) judged += p.judged;
      std::printf("  times      consistent with the images: %zu of %zu adjacent pairs judged, "
                  "lowest share of rising codes %.3f\n",
                  judged, result.timeCheck.pairs.size(), result.timeCheck.minRisingFraction());
    }
    std::printf("  merge      %llu pixels saturated in every exposure (shortest exposure's lower "
                "bound), %llu dark in every exposure\n",
                static_cast<unsigned long long>(result.merge.saturatedEverywhere),
                static_cast<unsigned long long>(result.merge.darkEverywhere));
    if (result.merge.uncovered)
      std::printf("  coverage   %llu pixels covered by no frame (alpha 0 or outside every aligned frame): "
                  "written as 0\n",
                  static_cast<unsigned long long>(result.merge.uncovered));
    if (result.merge.neutralLowerBounds)
      std::printf("  lamps      %llu pixels clipped or in the top band in every channel: neutral "
                  "lower bound (the largest channel's)\n",
                  static_cast<unsigned long long>(result.merge.neutralLowerBounds));
    if (report.clampedSamples)
      std::printf("  output     %llu samples clamped to the file type's range\n",
                  static_cast<unsigned long long>(report.clampedSamples));
    std::printf("  scale      radiance relative to the response's gauge (g = 0 mid-range), per "
                "second of exposure\n");
    std::printf("  time       %.0f ms\n",
                std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  return 0;
}

}  // namespace

Command addAssembleCommand(CLI::App& app) {
  auto o = std::make_shared<AssembleCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "assemble",
      "Merge bracketed LDR exposures (8/16-bit PNG, JPEG, TIFF) into one HDR radiance map, "
      "recovering the camera response (Debevec-Malik on Ceres)");
  sub->add_option("images", o->images, "The bracket's images (or use --list)");
  sub->add_option("-o,--output", o->output, "Output radiance map (.exr, .hdr or .tif)")->required();
  sub->add_option("--list", o->list,
                  "Exposure list: lines 'file seconds' (1/250 or 0.004), '#' comments, paths "
                  "relative to the list");
  sub->add_option("--times", o->times,
                  "Exposure times in seconds, one per image: 1/250,1/60,1/15 (default: EXIF, "
                  "time x ISO / f-number^2)");
  sub->add_option("--response", o->response,
                  "debevec (default), robertson, linear (raw data) or a saved FILE.csv")
      ->capture_default_str();
  sub->add_option("--lambda", o->lambda, "Smoothness of the Debevec response (scale-free)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--save-response", o->saveResponse, "Write the curve as CSV: z,r,g,b (ln exposure)");
  sub->add_option("--plot-response", o->plotResponse, "Draw the curve as an SVG plot");
  sub->add_flag("--align", o->align,
                "Register the images first: translation, similarity or homography, chosen per frame by "
                "the data (MTB shift refined by ECC on log-gradients); borders are left to the "
                "frames that cover them");
  sub->add_flag("--align-crop", o->alignCrop,
                "With --align (implied): crop the result to the area every frame covers");
  sub->add_flag("--no-time-check", o->noTimeCheck,
                "Assemble even when the exposure times contradict the images (a brighter frame "
                "given a shorter time)");
  sub->add_flag("--float", o->fullFloat, "Write 32-bit float instead of half");
  sub->add_option("--compression", o->compression,
                  "OpenEXR compression (lossless piz is fastest on photographs; zip, none, ...)")
      ->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (0: one per core; results do not depend on it)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("-q,--quiet", o->quiet, "No progress bar and no report");
  o->read.add(*sub);
  return [o] { return runAssemble(*o); };
}

}  // namespace probe::cli
