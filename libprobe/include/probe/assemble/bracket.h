// A bracket: LDR exposures of one scene, their code values untouched, and the relative exposure
// of each. Loading checks everything a merge relies on, with one clear Error per problem.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "probe/core/image.h"
#include "probe/core/image_io.h"

namespace probe {

struct ExposureListEntry {
  std::filesystem::path file;  // resolved relative to the list's folder
  double seconds = 0;
};

// Parses "1/250", "0.004", "2", "1/3.2": a positive, finite number of seconds, or throws.
double parseSeconds(std::string_view text);

// "1/250,1/60,1/15" -> seconds.
std::vector<double> parseTimes(std::string_view commaSeparated);

// A list file: one `file seconds` per line, '#' starts a comment, blank lines ignored; paths are
// relative to the list's folder. Errors name the list and the line.
std::vector<ExposureListEntry> readExposureList(const std::filesystem::path& list);

// Per frame of a bracket, empty (says nothing of that frame) or one byte per pixel: coverage
// (Bracket::coverage), the pixels a response solve leaves out (recoverResponseDebevec's
// `excluded`), motion masks (deghost.h).
using FrameMasks = std::vector<std::vector<std::uint8_t>>;

struct Bracket {
  std::vector<CodeImage> images;
  std::vector<std::filesystem::path> files;
  // Relative exposure of each image: seconds, or t * ISO / N^2 when the bracket varies ISO or
  // aperture (both in the same units across the bracket).
  std::vector<double> exposures;
  std::string exposureSource;  // "list", "times" or "EXIF"
  // Coverage, per image, for frames that had an alpha channel (align_image_stack's RGBA TIFFs):
  // 1 where the frame covers the pixel. Empty (all images) or one per image, each empty (covers
  // everything) or one byte per pixel. See takeCoverage.
  FrameMasks coverage;
  bool covered(std::size_t image, std::size_t pixel) const {
    return image >= coverage.size() || coverage[image].empty() || coverage[image][pixel] != 0;
  }

  int width() const { return images.empty() ? 0 : images.front().width; }
  int height() const { return images.empty() ? 0 : images.front().height; }
  int channels() const { return images.empty() ? 0 : images.front().channels; }
  int bits() const { return images.empty() ? 8 : images.front().bitsPerSample; }
  int maxCode() const { return (1 << bits()) - 1; }
  std::size_t size() const { return images.size(); }
  // Indices of the images from the shortest exposure to the longest.
  std::vector<std::size_t> byExposure() const;
};

// Indices into `exposures` from the shortest to the longest (ties in index order).
std::vector<std::size_t> byExposure(const std::vector<double>& exposures);

// Alpha is coverage, not colour: removes the alpha channel (image.alphaChannel) from the image and
// returns its coverage, 1 where alpha is at its top code and 0 elsewhere: partial alpha (the
// interpolated edge of a warped frame) mixes the frame with what lies outside it and is treated
// as not covered. The colour codes of uncovered pixels are set to 0, which no test of "well
// exposed" accepts. Empty (and the image untouched) when it has no alpha channel.
std::vector<std::uint8_t> takeCoverage(CodeImage& image);

// Whether a bracket's frames must share one size: they must for a merge; `probe assemble --ball`
// loads frames of any size and resamples them to one (ball_bracket.h), then validates as usual.
enum class FrameSizes { Same, Any };

// Reads the images and takes their exposures from `seconds` (one per file) or, when it is
// empty, from EXIF. Throws probe::Error for: fewer than 2 images; an unreadable image; images of
// different sizes, channel counts or bit depths; missing, non-positive or repeated exposures.
// Files decode on `threads` threads (probe/core/parallel.h: 0 = one per hardware thread).
Bracket loadBracket(const std::vector<std::filesystem::path>& files,
                    const std::vector<double>& seconds, const ReadLimits& limits = {},
                    int threads = 0, FrameSizes sizes = FrameSizes::Same);

// The images and times an exposure list names (see readExposureList).
Bracket loadBracketFromList(const std::filesystem::path& list, const ReadLimits& limits = {},
                            int threads = 0, FrameSizes sizes = FrameSizes::Same);

// The same checks on a bracket built in memory (the simulator's, a test's).
void validateBracket(const Bracket& bracket, FrameSizes sizes = FrameSizes::Same);

}  // namespace probe
