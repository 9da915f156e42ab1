#include "probe/assemble/assemble.h"

#include <algorithm>

#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

namespace {

// Every step, the merge by `sink` (which may fill the result's radiance).
AssembleResult run(Bracket& bracket, const AssembleOptions& options,
                   const std::function<void(AssembleResult&, Merger&)>& sink) {
  validateBracket(bracket);
  AssembleResult result;
  result.crop = {0, 0, bracket.width(), bracket.height()};
  if (options.align) {
    result.registration = registerBracket(bracket, options.alignment, options.threads);
    warpBracket(bracket, result.registration, options.threads);
    if (options.alignCrop) result.crop = cropToCommonCoverage(bracket);
  }
  result.levels = estimateLevels(bracket, options.threads);
  bool anyWellExposed = false;
  const int channels = bracket.channels();
  for (const CodeImage& image : bracket.images) {
    visitCodes(image, [&](const auto* codes) {
      for (std::size_t p = 0; p < image.pixelCount() && !anyWellExposed; ++p)
        anyWellExposed = detail::wellExposed(codes + p * channels, result.levels, channels);
    });
    if (anyWellExposed) break;
  }
  if (!anyWellExposed)
    throw Error(
        "no pixel is well exposed in any image of the bracket (all at or beyond the black "
        "or saturation level)");
  // Before the solve: a contradicting list gives a flat or bent response and a wrong merge,
  // with no error of its own.
  if (options.checkTimes)
    result.timeCheck = checkExposureOrder(bracket, result.levels, options.threads);
  if (options.refineTimes) {
    if (options.method == ResponseMethod::Robertson)
      throw Error(
          "refining the exposure times needs the Debevec solve, a linear camera or a saved "
          "curve (Robertson's iteration assumes the times)");
    if (bracket.size() < 3 && options.method == ResponseMethod::Debevec)
      throw Error(
          "refining the exposure times with the Debevec solve needs 3 or more images: with "
          "two, their one ratio is exactly what the solve cannot tell from the curve");
    result.nominalExposures = bracket.exposures;
  }
  auto solve = [&] {
    switch (options.method) {
      case ResponseMethod::Debevec: {
        DebevecOptions debevec = options.debevec;
        debevec.refineExposures = options.refineTimes;
        result.curve = recoverResponseDebevec(bracket, result.levels, debevec, &result.response,
                                              options.threads);
        if (options.refineTimes) {
          bracket.exposures = result.response.refinedExposures;
          result.refinePower = result.response.refinePower;
        }
        break;
      }
      case ResponseMethod::Robertson: {
        result.curve = recoverResponseRobertson(bracket, result.levels, options.robertson,
                                                &result.response, options.threads);
        break;
      }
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
  };
  solve();
  if (options.refineTimes && options.method != ResponseMethod::Debevec)
    bracket.exposures = refineExposuresWithCurve(bracket, result.curve, result.levels);
  MergeOptions merge;
  if (options.deghost) {
    const DeghostOptions& deghosting = options.deghosting;
    result.deghost =
        detectMotion(bracket, result.curve, result.levels, deghosting, options.threads);
    double most = 0;
    for (double f : result.deghost.motionFraction) most = std::max(most, f);
    const bool recovered =
        options.method == ResponseMethod::Debevec || options.method == ResponseMethod::Robertson;
    if (options.resolveWithoutMotion && recovered && most > kResolveMotionShare) {
      // The moving pixels out of the sampling, as uncovered (a mask of at least half: the
      // feathered edge is mostly still), then the solve and the detection again.
      {
        struct Restore {  // the caller's coverage back, whatever the solve throws
          Bracket& bracket;
          std::vector<std::vector<std::uint8_t>> coverage;
          ~Restore() { bracket.coverage = std::move(coverage); }
        } restore{bracket, bracket.coverage};
        bracket.coverage.resize(bracket.size());
        for (std::size_t j = 0; j < bracket.size(); ++j) {
          const std::vector<std::uint8_t>& mask = result.deghost.masks[j];
          if (mask.empty()) continue;
          if (bracket.coverage[j].empty()) bracket.coverage[j].assign(mask.size(), 1);
          for (std::size_t p = 0; p < mask.size(); ++p)
            if (mask[p] >= 128) bracket.coverage[j][p] = 0;
        }
        if (options.refineTimes) bracket.exposures = result.nominalExposures;
        solve();
      }
      result.deghost =
          detectMotion(bracket, result.curve, result.levels, deghosting, options.threads);
      result.resolvedWithoutMotion = true;
    }
    merge.motion = &result.deghost.masks;
  }
  Merger merger(bracket, result.curve, result.levels, merge, options.threads);
  sink(result, merger);
  result.merge = merger.report();
  return result;
}

}  // namespace

AssembleResult assemble(Bracket& bracket, const AssembleOptions& options) {
  return run(bracket, options, [](AssembleResult& result, Merger& merger) {
    result.radiance = Image(merger.width(), merger.height(), merger.channels());
    merger.merge(0, merger.height(), result.radiance.pixels.data());
  });
}

AssembleResult assemble(Bracket& bracket, const AssembleOptions& options, const MergeSink& merge) {
  return run(bracket, options,
             [&](AssembleResult& result, Merger& merger) { merge(result, merger); });
}

}  // namespace probe
