#include "probe/assemble/assemble.h"

#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

AssembleResult assemble(Bracket& bracket, const AssembleOptions& options) {
  validateBracket(bracket);
  AssembleResult result;
  result.crop = {0, 0, bracket.width(), bracket.height()};
  if (options.align) {
    result.registration = registerBracket(bracket, options.alignment);
    warpBracket(bracket, result.registration);
    if (options.alignCrop) result.crop = cropToCommonCoverage(bracket);
  }
  result.levels = estimateLevels(bracket, options.threads);
  bool anyWellExposed = false;
  const int channels = bracket.channels();
  for (const CodeImage& image : bracket.images) {
    for (std::size_t p = 0; p < image.pixelCount() && !anyWellExposed; ++p)
      anyWellExposed = detail::wellExposed(image.codes.data() + p * channels, result.levels, channels);
    if (anyWellExposed) break;
  }
  if (!anyWellExposed)
    throw Error("no pixel is well exposed in any image of the bracket (all at or beyond the black "
                "or saturation level)");
  // Before the solve: a contradicting list gives a flat or bent response and a wrong merge,
  // with no error of its own.
  if (options.checkTimes) result.timeCheck = checkExposureOrder(bracket, result.levels);
  switch (options.method) {
    case ResponseMethod::Debevec: {
      DebevecOptions debevec = options.debevec;
      debevec.threads = options.threads;  // one threads value for the whole call
      result.curve = recoverResponseDebevec(bracket, result.levels, debevec, &result.response);
      break;
    }
    case ResponseMethod::Robertson: {
      RobertsonOptions robertson = options.robertson;
      robertson.threads = options.threads;
      result.curve = recoverResponseRobertson(bracket, result.levels, robertson, &result.response);
      break;
    }
    case ResponseMethod::Linear:
      result.curve = linearResponse(result.levels, bracket.bits());
      break;
    case ResponseMethod::File:
      result.curve = loadResponseCsv(options.responseFile);
      if (result.curve.bits != bracket.bits() || result.curve.channels() != bracket.channels())
        throw Error(options.responseFile,
                    "is a " + std::to_string(result.curve.bits) + "-bit, " +
                        std::to_string(result.curve.channels()) + "-channel curve; the images are " +
                        std::to_string(bracket.bits()) + "-bit with " +
                        std::to_string(bracket.channels()) + " channels");
      break;
  }
  MergeOptions merge;
  merge.threads = options.threads;
  result.radiance = mergeExposures(bracket, result.curve, result.levels, merge, &result.merge);
  return result;
}

}  // namespace probe
