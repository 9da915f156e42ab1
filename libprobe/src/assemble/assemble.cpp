#include "probe/assemble/assemble.h"

#include <algorithm>

#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

namespace {

void requireWellExposedPixel(const Bracket& bracket, const SensorLevels& levels) {
  bool anyWellExposed = false;
  const int channels = bracket.channels();
  for (const CodeImage& image : bracket.images) {
    visitCodes(image, [&](const auto* codes) {
      for (std::size_t p = 0; p < image.pixelCount() && !anyWellExposed; ++p)
        anyWellExposed = detail::wellExposed(codes + p * channels, levels, channels);
    });
    if (anyWellExposed) break;
  }
  if (!anyWellExposed)
    throw Error(
        "no pixel is well exposed in any image of the bracket (all at or beyond the black "
        "or saturation level)");
}

void requireRefinable(const Bracket& bracket, const AssembleOptions& options) {
  if (options.method == ResponseMethod::Robertson)
    throw Error(
        "refining the exposure times needs the Debevec solve, a linear camera or a saved "
        "curve (Robertson's iteration assumes the times)");
  if (bracket.size() < 3 && options.method == ResponseMethod::Debevec)
    throw Error(
        "refining the exposure times with the Debevec solve needs 3 or more images: with "
        "two, their one ratio is exactly what the solve cannot tell from the curve");
}

// The response by the options' method into result.curve and result.response, the frames' pixels
// in `excluded` left out of a recovery; a joint Debevec solve's refined exposures into
// result.exposures.
void solveResponse(const Bracket& bracket, const AssembleOptions& options,
                   const FrameMasks& excluded, AssembleResult& result) {
  switch (options.method) {
    case ResponseMethod::Debevec: {
      DebevecOptions debevec = options.debevec;
      debevec.refineExposures = options.refineTimes;
      result.curve = recoverResponseDebevec(bracket, result.levels, debevec, &result.response,
                                            options.threads, excluded);
      if (options.refineTimes) {
        result.exposures = result.response.refinedExposures;
        result.refinePower = result.response.refinePower;
      }
      break;
    }
    case ResponseMethod::Robertson:
      result.curve = recoverResponseRobertson(bracket, result.levels, options.robertson,
                                              &result.response, options.threads, excluded);
      break;
    case ResponseMethod::Linear:
      result.curve = linearResponse(result.levels, bracket.bits());
      break;
    case ResponseMethod::File:
      result.curve = loadResponseCsv(options.responseFile);
      if (result.curve.bits != bracket.bits() || result.curve.channels() != bracket.channels())
        throw Error(options.responseFile, "is a " + std::to_string(result.curve.bits) + "-bit, " +
                                              std::to_string(result.curve.channels()) +
                                              "-channel curve; the images are " +
                                              std::to_string(bracket.bits()) + "-bit with " +
                                              std::to_string(bracket.channels()) + " channels");
      break;
  }
}

// The moving pixels as a solve's exclusions: where a frame's motion mask is at least half (the
// feathered edge is mostly still), a mask for every frame that has one.
FrameMasks movingPixels(const DeghostResult& deghost) {
  FrameMasks excluded(deghost.masks.size());
  for (std::size_t j = 0; j < deghost.masks.size(); ++j) {
    const std::vector<std::uint8_t>& mask = deghost.masks[j];
    excluded[j].resize(mask.size());
    for (std::size_t p = 0; p < mask.size(); ++p) excluded[j][p] = mask[p] >= 128 ? 1 : 0;
  }
  return excluded;
}

// Motion into result.deghost; with resolveWithoutMotion and a recovered response, the response
// solved again without the moving pixels and the motion found again through the new curve.
void deghost(const Bracket& bracket, const AssembleOptions& options, AssembleResult& result) {
  const DeghostOptions& deghosting = options.deghosting;
  result.deghost = detectMotion(bracket, result.curve, result.levels, deghosting, result.exposures,
                                options.threads);
  double most = 0;
  for (double f : result.deghost.motionFraction) most = std::max(most, f);
  const bool recovered =
      options.method == ResponseMethod::Debevec || options.method == ResponseMethod::Robertson;
  if (!(options.resolveWithoutMotion && recovered && most > kResolveMotionShare)) return;
  result.exposures = bracket.exposures;
  solveResponse(bracket, options, movingPixels(result.deghost), result);
  result.deghost = detectMotion(bracket, result.curve, result.levels, deghosting, result.exposures,
                                options.threads);
  result.resolvedWithoutMotion = true;
}

// Every step, the merge by `sink` (which may fill the result's radiance).
AssembleResult run(const Bracket& given, const AssembleOptions& options,
                   const std::function<void(AssembleResult&, Merger&)>& sink) {
  validateBracket(given);
  AssembleResult result;
  result.crop = {0, 0, given.width(), given.height()};
  // Aligned, the steps read the resampled copy; otherwise the given frames.
  Bracket aligned;
  if (options.align) {
    result.registration = registerBracket(given, options.alignment, options.threads);
    aligned = given;
    warpBracket(aligned, result.registration, options.threads);
    if (options.alignCrop) result.crop = cropToCommonCoverage(aligned);
  }
  const Bracket& bracket = options.align ? aligned : given;
  result.levels = estimateLevels(bracket, options.threads);
  requireWellExposedPixel(bracket, result.levels);
  // Before the solve: a contradicting list gives a flat or bent response and a wrong merge,
  // with no error of its own.
  if (options.checkTimes)
    result.timeCheck = checkExposureOrder(bracket, result.levels, options.threads);
  if (options.refineTimes) requireRefinable(bracket, options);
  result.exposures = bracket.exposures;
  solveResponse(bracket, options, {}, result);
  if (options.refineTimes && options.method != ResponseMethod::Debevec)
    result.exposures = refineExposuresWithCurve(bracket, result.curve, result.levels);
  if (options.deghost) deghost(bracket, options, result);
  Merger merger(bracket, result.curve, result.levels, result.deghost.masks, result.exposures,
                options.threads);
  sink(result, merger);
  result.merge = merger.report();
  return result;
}

}  // namespace

AssembleResult assemble(const Bracket& bracket, const AssembleOptions& options) {
  return run(bracket, options, [](AssembleResult& result, Merger& merger) {
    result.radiance = Image(merger.width(), merger.height(), merger.channels());
    merger.merge(0, merger.height(), result.radiance.pixels.data());
  });
}

AssembleResult assemble(const Bracket& bracket, const AssembleOptions& options,
                        const MergeSink& merge) {
  return run(bracket, options,
             [&](AssembleResult& result, Merger& merger) { merge(result, merger); });
}

}  // namespace probe
