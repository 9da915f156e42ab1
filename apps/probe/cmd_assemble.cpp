// `probe assemble`: bracketed LDR photos to one scene-linear HDR radiance map.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.h"
#include "number_list.h"
#include "probe/assemble/assemble.h"
#include "probe/assemble/ball_bracket.h"
#include "probe/ball/ball_attribute.h"
#include "probe/core/error.h"
#include "probe/core/exposure.h"
#include "probe/core/image_io.h"
#include "progress.h"
#include "quiet_stderr.h"
#include "read_limits_option.h"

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
  bool deghost = true;
  std::string reference;
  std::string saveMasks;
  bool alignCrop = false;
  bool noTimeCheck = false;
  bool refineTimes = false;
  bool fullFloat = false;
  std::string compression = "piz";
  int threads = 0;
  bool quiet = false;
  ReadLimitOptions read;
  // --ball [auto|cx,cy,r]: `ballGiven` when the option is there; `ball` its value (may be empty).
  bool ballGiven = false;
  std::string ball;
};

// --ball takes an optional value, so `--ball 0.png 1.png` hands it the first image: a value that is
// neither "auto" nor a list of numbers goes back among the images, where the command line put it.
void takeBackBallImage(AssembleCliOptions& o, const CLI::App& sub, const CLI::Option* ballOption,
                       const CLI::Option* imagesOption) {
  if (o.ball.empty() || o.ball == "auto" || o.ball.find(',') != std::string::npos) return;
  std::size_t before = 0;
  for (const CLI::Option* opt : sub.parse_order()) {
    if (opt == ballOption) break;
    if (opt == imagesOption) ++before;
  }
  o.images.insert(o.images.begin() + static_cast<std::ptrdiff_t>(std::min(before, o.images.size())),
                  o.ball);
  o.ball = "auto";
}

std::string join(const std::vector<int>& values) {
  std::string out;
  for (int v : values) out += (out.empty() ? "" : ", ") + std::to_string(v);
  return out;
}

// The index of `given` among the bracket's files: the same file, or failing that the same name
// as written (a list's entries are resolved relative to the list).
int referenceIndex(const Bracket& bracket, const std::string& given) {
  std::error_code ec;
  for (std::size_t j = 0; j < bracket.files.size(); ++j)
    if (std::filesystem::equivalent(bracket.files[j], given, ec)) return static_cast<int>(j);
  for (std::size_t j = 0; j < bracket.files.size(); ++j)
    if (bracket.files[j].filename() == std::filesystem::path(given).filename() &&
        !std::filesystem::exists(given, ec))
      return static_cast<int>(j);
  std::string names;
  for (const auto& f : bracket.files) names += (names.empty() ? "" : ", ") + f.filename().string();
  throw Error("--reference " + given + " is not one of the bracket's images (" + names + ")");
}

// One 8-bit PNG per frame, 255 where the frame was left out as motion, each written atomically.
// The masks are on the assembled grid (the crop's size).
void saveMasks(const std::filesystem::path& folder, const Bracket& bracket, const PixelRect& grid,
               const DeghostResult& deghost) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw Error(folder, "cannot create the masks' folder: " + ec.message());
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    CodeImage mask(grid.width, grid.height, 1, 8);
    std::copy(deghost.masks[j].begin(), deghost.masks[j].end(),
              mask.codes.begin());  // empty: all 0
    writeCodeImage(folder / (bracket.files[j].stem().string() + ".motion.png"), mask);
  }
}

// The report `probe assemble` prints (without -q): what was found and done, a line a step.
void printAssembleReport(const AssembleCliOptions& o, const AssembleOptions& options,
                         const Bracket& bracket, const AssembleResult& result,
                         const BallBracketResult& ball, const WriteReport& report,
                         const std::filesystem::path& out, double milliseconds) {
  std::printf("assembled %zu images (%d x %d, %d-bit, exposures from %s) -> %s\n", bracket.size(),
              result.crop.width, result.crop.height, bracket.bits(), bracket.exposureSource.c_str(),
              out.string().c_str());
  std::printf("  levels     black %s; saturation %s", join(result.levels.black).c_str(),
              join(result.levels.saturation).c_str());
  if (result.levels.ringing > 0)
    std::printf(" (clip levels %s less %d codes of JPEG ringing round clipped areas, %s)",
                join(result.levels.clip).c_str(), result.levels.ringing,
                result.levels.ringingSamples >= kMinRingingSamples
                    ? ("measured on " + std::to_string(result.levels.ringingSamples) +
                       " pixels inside them")
                          .c_str()
                    : "the default: too few pixels inside them to measure");
  std::printf("\n");
  const ResponseReport& r = result.response;
  if (options.method == ResponseMethod::Debevec) {
    std::string costs;
    for (double c : r.finalCost) {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%s%.4g", costs.empty() ? "" : ", ", c);
      costs += buffer;
    }
    std::printf(
        "  response   Debevec-Malik on Ceres: %d knots per channel (%d code%s each), "
        "%d samples, lambda %g; final cost %s; iterations %s; monotone after %s "
        "solve(s); %.0f ms\n",
        r.knots, r.codesPerKnot, r.codesPerKnot == 1 ? "" : "s", r.samples, r.lambda, costs.c_str(),
        join(r.iterations).c_str(), join(r.monotonePasses).c_str(), 1e3 * r.seconds);
    std::string residuals, noise;
    for (std::size_t c = 0; c < r.residualCodes.size(); ++c) {
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%s%.2f", c ? ", " : "", r.residualCodes[c]);
      residuals += buffer;
      std::snprintf(buffer, sizeof buffer, "%s%.2f", c ? ", " : "", r.noiseCodes[c]);
      noise += buffer;
    }
    std::printf(
        "  fit        residual per sample %s code levels RMS (noise of a sample %s; "
        "%.1fx)\n",
        residuals.c_str(), noise.c_str(), r.residualOverNoise());
  } else if (options.method == ResponseMethod::Robertson) {
    std::printf("  response   Robertson: %d samples; iterations %s; %.0f ms\n", r.samples,
                join(r.iterations).c_str(), 1e3 * r.seconds);
  } else {
    std::printf("  response   %s\n", result.curve.method.c_str());
  }
  if (result.resolvedWithoutMotion) {
    std::printf(
        "  response   solved again without the moving pixels (more than %.0f %% of a frame "
        "moved): "
        "the fit above is that solve's\n",
        100 * kResolveMotionShare);
  }
  if (o.ballGiven) {
    std::printf(
        "  ball       every frame resampled (bicubic on codes) to a %d x %d square centred on "
        "its "
        "ball, side twice the largest radius; the ball is the square's inscribed circle "
        "(written as %s = %s); square pixels outside a frame are left uncovered\n",
        ball.size, ball.size, kBallAttribute, formatBallAttribute(ball.circle).c_str());
    for (std::size_t j = 0; j < ball.frames.size(); ++j) {
      const BallBracketFrame& f = ball.frames[j];
      std::printf("  frame      %s %d x %d: ball at %.2f, %.2f, radius %.2f",
                  bracket.files[j].filename().string().c_str(), f.width, f.height, f.circle.cx,
                  f.circle.cy, f.circle.radius);
      if (f.found && f.bracketCircle) {
        std::printf(
            " (the bracket's circle: no rim of the bracket's radius convinced in this frame; the "
            "frames are "
            "of one size and at least half agree on one circle), scale %.4f\n",
            0.5 * ball.size / f.circle.radius);
      } else if (f.found) {
        std::printf(
            " (rim support %.0f %% of the visible %.0f %%%s, fit RMS %.2f px), scale %.4f\n",
            100 * f.support, 100 * f.visible,
            f.withPrior ? ", accepted at the other frames' radius" : "", f.rms,
            0.5 * ball.size / f.circle.radius);
      } else {
        std::printf(" (given), scale %.4f\n", 0.5 * ball.size / f.circle.radius);
      }
    }
  }
  if (options.align) {
    // One line per frame: the motion that brings it onto the reference, at the frame's centre.
    const std::vector<std::size_t> order = bracket.byExposure();
    std::printf(
        "  align      reference %s (the middle exposure); frames resampled bicubically on "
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
  if (options.refineTimes) {
    std::string ratios;
    const std::size_t n = bracket.size();
    for (std::size_t j = 0; j < n; ++j) {
      char buffer[160];
      std::snprintf(buffer, sizeof buffer, "%s%s %s s -> %.6g s (%+.1f %%)", j ? ", " : "",
                    bracket.files[j].filename().string().c_str(),
                    formatSeconds(bracket.exposures[j]).c_str(), result.exposures[j],
                    100.0 * (result.exposures[j] / bracket.exposures[j] - 1));
      ratios += buffer;
    }
    std::printf("  refined    %s\n", ratios.c_str());
    if (options.method == ResponseMethod::Debevec)
      std::printf(
          "             (ratios from the images up to one common power, which the "
          "nominal list sets: %.4f; with a linear or saved curve the images fix it too)\n",
          result.refinePower);
  }
  if (options.checkTimes) {
    std::size_t judged = 0;
    for (const ExposurePair& p : result.timeCheck.pairs) judged += p.judged;
    std::printf(
        "  times      consistent with the images: %zu of %zu adjacent pairs judged, "
        "lowest share of rising codes %.3f\n",
        judged, result.timeCheck.pairs.size(), result.timeCheck.minRisingFraction());
  }
  std::printf(
      "  merge      %llu pixels saturated in every exposure (shortest exposure's lower "
      "bound), %llu dark in every exposure\n",
      static_cast<unsigned long long>(result.merge.saturatedEverywhere),
      static_cast<unsigned long long>(result.merge.darkEverywhere));
  if (o.deghost) {
    const DeghostResult& d = result.deghost;
    std::printf("  deghost    reference %s (%s)",
                bracket.files[d.reference].filename().string().c_str(),
                o.reference.empty() ? "most well-exposed pixels" : "given");
    std::printf(
        "; %llu pixels clipped in the reference with no consistent source (kept at its bound)\n",
        static_cast<unsigned long long>(d.noConsistentSource));
    std::string fractions;
    for (std::size_t j = 0; j < bracket.size(); ++j) {
      if (static_cast<int>(j) == d.reference) continue;
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.2f %%", 100.0 * d.motionFraction[j]);
      fractions +=
          (fractions.empty() ? "" : ", ") + bracket.files[j].filename().string() + " " + buffer;
    }
    std::printf("  motion     share of each frame's measurements left out as moving: %s\n",
                fractions.c_str());
  }
  if (result.merge.uncovered)
    std::printf(
        "  coverage   %llu pixels covered by no frame (alpha 0 or outside every aligned frame): "
        "written as 0\n",
        static_cast<unsigned long long>(result.merge.uncovered));
  if (result.merge.neutralLowerBounds)
    std::printf(
        "  lamps      %llu pixels clipped or in the top band in every channel: neutral "
        "lower bound (the largest channel's)\n",
        static_cast<unsigned long long>(result.merge.neutralLowerBounds));
  if (result.merge.sharedLowerBounds)
    std::printf(
        "  clipped    %llu pixels clipped in every exposure in some channels, measured in "
        "others: the "
        "clipped channels share one lower bound, at least the measured ones\n",
        static_cast<unsigned long long>(result.merge.sharedLowerBounds));
  if (report.clampedSamples)
    std::printf("  output     %llu samples clamped to the file type's range\n",
                static_cast<unsigned long long>(report.clampedSamples));
  std::printf(
      "  scale      radiance relative to the response's gauge (g = 0 mid-range), per "
      "second of exposure\n");
  std::printf("  time       %.0f ms\n", milliseconds);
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
  options.deghost = o.deghost;
  if (!o.deghost && (!o.reference.empty() || !o.saveMasks.empty()))
    throw Error(std::string(o.reference.empty() ? "--save-masks" : "--reference") +
                " needs deghosting, which --no-deghost turned off");
  options.checkTimes = !o.noTimeCheck;
  options.refineTimes = o.refineTimes;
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

  BallBracketOptions ballOptions;
  if (o.ballGiven) {
    if (options.align)
      throw Error("--ball centres every frame on its ball, which aligns them: leave out --align");
    if (!o.ball.empty() && o.ball != "auto") {
      const std::vector<double> b = parseNumberList("--ball", o.ball, "240,240,236", 3);
      if (!(b[2] > 0)) throw Error("--ball " + o.ball + ": the radius must be positive");
      ballOptions.circle = Circle{b[0], b[1], b[2]};
    }
  }

  Progress progress(o.ballGiven ? 5 : 4, o.quiet);
  progress.step("reading the images");
  const FrameSizes sizes = o.ballGiven ? FrameSizes::Any : FrameSizes::Same;
  Bracket bracket = [&] {
    QuietStderr silence;
    const ReadLimits limits = o.read.limits();
    return o.list.empty() ? loadBracket(files, seconds, limits, o.threads, sizes)
                          : loadBracketFromList(o.list, limits, o.threads, sizes);
  }();
  BallBracketResult ball;
  if (o.ballGiven) {
    progress.step(ballOptions.circle ? "centring the frames on the given ball"
                                     : "finding the ball in every frame");
    QuietStderr silence;
    ball = centreBallBracket(bracket, ballOptions);
  }
  if (!o.reference.empty()) options.deghosting.reference = referenceIndex(bracket, o.reference);
  progress.step(options.align ? "aligning, recovering the response" : "recovering the response");
  WriteOptions write;
  write.exrPixelType = o.fullFloat ? PixelType::Float : PixelType::Half;
  write.exrCompression = o.compression;
  WriteReport report;
  // The merge streams into the write, a band at a time: the float image (144 MB for 12 MP) is
  // never held, and its memory never touched.
  AssembleResult result =
      assemble(bracket, options, [&](const AssembleResult& so_far, Merger& merger) {
        progress.step("merging and writing " + out.string());
        Image layout;
        layout.width = merger.width();
        layout.height = merger.height();
        layout.channels = merger.channels();
        layout.channelNames = defaultChannelNames(layout.channels);
        layout.attributes.set("probe:response", so_far.curve.method);
        layout.attributes.set("probe:exposureSource", bracket.exposureSource);
        if (o.ballGiven) layout.attributes.set(kBallAttribute, formatBallAttribute(ball.circle));
        std::vector<float> band;
        report = writeImageRows(
            out, layout,
            [&](int y0, int y1) {
              band.resize(static_cast<std::size_t>(y1 - y0) * layout.width * layout.channels);
              merger.merge(y0, y1, band.data());
              return band.data();
            },
            write, o.threads);
      });
  if (!o.saveResponse.empty()) saveResponseCsv(o.saveResponse, result.curve);
  if (!o.plotResponse.empty()) plotResponseSvg(o.plotResponse, result.curve);
  if (!o.saveMasks.empty()) saveMasks(o.saveMasks, bracket, result.crop, result.deghost);
  progress.done();

  if (result.response.implausibleFit())
    std::fprintf(stderr,
                 "probe: warning: the response fit's residual is %.0f times the noise, more than "
                 "any camera gives: likely wrong exposure times, a scene that moved between "
                 "frames%s\n",
                 result.response.residualOverNoise(),
                 options.align ? " or frames the alignment could not register"
                               : " or misaligned frames (try --align)");
  if (!o.quiet)
    printAssembleReport(o, options, bracket, result, ball, report, out,
                        std::chrono::duration<double, std::milli>(Clock::now() - start).count());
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
  sub->add_option("--save-response", o->saveResponse,
                  "Write the curve as CSV: z,r,g,b (ln exposure)");
  sub->add_option("--plot-response", o->plotResponse, "Draw the curve as an SVG plot");
  sub->add_flag("--align", o->align,
                "Register the images first: translation, similarity, camera turn or homography, "
                "chosen per frame by "
                "the data (MTB shift refined by ECC on log-gradients); borders are left to the "
                "frames that cover them");
  sub->add_flag("--align-crop", o->alignCrop,
                "With --align (implied): crop the result to the area every frame covers");
  sub->add_flag("--deghost,!--no-deghost", o->deghost,
                "Deghosting, on by default: find what moved between the frames (people, cars, "
                "leaves) against the reference frame, through a noise model measured on the "
                "bracket, and merge it once, as the reference saw it. A static scene comes out as "
                "without it (simulated static brackets: bit for bit, nothing is found to have "
                "moved); --no-deghost averages every frame");
  sub->add_option("--reference", o->reference,
                  "The deghosting reference, one of the images (default: the one with the most "
                  "well-exposed pixels, ties to the middle one)");
  sub->add_option("--save-masks", o->saveMasks,
                  "Write each frame's motion mask to this folder: NAME.motion.png, 8-bit, 255 = "
                  "left out as moving");
  sub->add_flag("--no-time-check", o->noTimeCheck,
                "Assemble even when the exposure times contradict the images (a brighter frame "
                "given a shorter time)");
  sub->add_flag("--refine-times", o->refineTimes,
                "Estimate the exposure ratios from the images (nominal shutter speeds are often a "
                "few percent off) and merge with them; with the Debevec solve the ratios are "
                "found up to one common power, which the given times set");
  sub->add_flag("--float", o->fullFloat, "Write 32-bit float instead of half");
  sub->add_option("--compression", o->compression,
                  "OpenEXR compression (lossless piz is fastest on photographs; zip, none, ...)")
      ->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (0: one per core; results do not depend on it)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("-q,--quiet", o->quiet, "No progress bar and no report");
  CLI::Option* ballOption =
      sub->add_option(
             "--ball", o->ball,
             "Mirror-ball bracket: find the ball in every frame (auto, the default) or take "
             "cx,cy,r (pixels, one circle for every frame), and resample each frame to one "
             "square centred on its ball before the merge; frames may differ in size (hand "
             "crops). The output is a mirror ball with its circle as the probe:ball attribute")
          ->expected(0, 1);
  CLI::Option* imagesOption = sub->get_option("images");
  o->read.add(*sub);
  return [o, sub, ballOption, imagesOption] {
    o->ballGiven = ballOption->count() > 0;
    if (o->ballGiven) takeBackBallImage(*o, *sub, ballOption, imagesOption);
    return runAssemble(*o);
  };
}

}  // namespace probe::cli
