// Motion detection between the exposures of a bracket (deghost.h states the model).
#include "probe/assemble/deghost.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>

#include "deghost_detail.h"
#include "opening.h"
#include "probe/core/error.h"
#include "response_detail.h"

namespace probe {

using namespace detail::deghost;

namespace {

// The points in groups such that points of different groups are more than `distance` apart
// (in both x and y: Chebyshev distance). Points are bucketed into squares of that side, and
// buckets that touch (8-neighbours) joined; groups may hold points farther apart than that.
std::vector<std::vector<cv::Point>> separateGroups(const std::vector<cv::Point>& points,
                                                   int distance) {
  const int side = std::max(1, distance);
  std::map<std::pair<int, int>, int> buckets;  // bucket -> its index
  std::vector<int> bucketOf(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::pair<int, int> key(points[i].x / side, points[i].y / side);
    const auto it = buckets.emplace(key, static_cast<int>(buckets.size())).first;
    bucketOf[i] = it->second;
  }
  std::vector<int> parent(buckets.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const auto& [key, index] : buckets)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = buckets.find({key.first + dx, key.second + dy});
        if (it != buckets.end()) parent[find(index)] = find(it->second);
      }
  std::map<int, std::vector<cv::Point>> groups;
  for (std::size_t i = 0; i < points.size(); ++i) groups[find(bucketOf[i])].push_back(points[i]);
  std::vector<std::vector<cv::Point>> out;
  for (auto& [root, group] : groups) out.push_back(std::move(group));
  return out;
}

// The test of one cell: every frame's codes there read once, and `flag(j)` for each frame j that
// disagrees with the reference (or the anchor that stands in for it). It depends on that cell's
// codes alone.
class CellTest {
 public:
  // One per thread: the test runs on the pool. ints, not chars: a store through a char may alias
  // anything, and the compiler reloaded every table's and frame's pointer after each.
  struct Scratch {
    std::vector<uint16_t> codes;
    std::vector<int> measured, flagged;
  };

  CellTest(const GridCodes& cells, const Agreement& agreement, const SensorLevels& levels,
           const std::vector<std::size_t>& order, int reference, int frames, int channels, int top)
      : cells_(cells),
        agreement_(agreement),
        levels_(levels),
        order_(order),
        toe_(toeLevels(levels)),
        rank_(frames),
        ref_(reference),
        frames_(frames),
        channels_(channels),
        top_(top) {
    for (int r = 0; r < frames; ++r) rank_[order[r]] = r;
  }

  template <typename Flag>
  void operator()(Scratch& scratch, std::size_t cell, Flag&& flag) const {
    const int ref = ref_, frames = frames_, channels = channels_;
    std::vector<int>& measured = scratch.measured;
    std::vector<int>& flagged = scratch.flagged;  // by the anchor's search, at this cell
    auto at = [&](int j) { return scratch.codes.data() + static_cast<std::size_t>(j) * channels; };
    auto load = [&](int j) {
      measured[j] = cells_.covered(j, cell);
      if (!measured[j]) return;
      cells_.load(j, cell, at(j));
      measured[j] = possible(at(j));
    };
    load(ref);
    if (!measured[ref]) return;  // nothing to compare with
    for (int j = 0; j < frames; ++j)
      if (j != ref) load(j);
    const uint16_t* zr = at(ref);
    // The reference near black carries almost no information (its noise is quantisation and
    // the black level's clipping, not a normal's): a disagreement there is not motion, and the
    // pixel takes the frames that measured it.
    if (detail::wellExposed(zr, levels_, channels) && inToe(zr, toe_, channels)) return;
    std::fill(flagged.begin(), flagged.end(), 0);
    const int anchor =
        detail::wellExposed(zr, levels_, channels) ? ref : findAnchor(scratch, zr, flag);
    for (int j = 0; j < frames; ++j) {
      // A frame near black there is no measure of motion either (and the merge gives it
      // almost no weight).
      if (j == ref || j == anchor || !measured[j] || flagged[j] || inToe(at(j), toe_, channels))
        continue;
      const bool ok = agrees(ref, zr, j, at(j)) &&
                      (anchor < 0 || anchor == ref || agrees(anchor, at(anchor), j, at(j)));
      if (!ok) flag(j);
    }
  }

 private:
  // A pixel with one channel at code 0 beside another at the top code is an impossible colour,
  // not a measurement (estimateLevels leaves it out too): the Memorial scans' pure-blue borders,
  // which move from frame to frame. It is never called motion, nor compared with: flagged, the
  // closing and feathering would spread a frame's border into its neighbouring pixels.
  bool possible(const uint16_t* z) const { return detail::possibleColour(z, channels_, top_); }

  // Does frame b's pixel (codes zb) agree with frame a's (za), in every channel? (b is never
  // the reference.)
  bool agrees(int a, const uint16_t* za, int b, const uint16_t* zb) const {
    for (int c = 0; c < channels_; ++c)
      if (!agreement_.band(a, b, c, za[c]).holds(zb[c])) return false;
    return true;
  }

  // The reference holds a bound here (zr): the nearest exposure that measures the pixel and
  // agrees with the bound stands in for it (shorter ones for a saturated pixel); the ones
  // passed on the way that disagree are flagged. -1: none.
  template <typename Flag>
  int findAnchor(Scratch& scratch, const uint16_t* zr, Flag&& flag) const {
    bool saturated = false;
    for (int c = 0; c < channels_; ++c) saturated |= zr[c] >= levels_.saturation[c];
    const int step = saturated ? -1 : 1;
    for (int r = rank_[ref_] + step; r >= 0 && r < frames_; r += step) {
      const int j = static_cast<int>(order_[r]);
      if (!scratch.measured[j]) continue;
      const uint16_t* zj = scratch.codes.data() + static_cast<std::size_t>(j) * channels_;
      if (!agrees(ref_, zr, j, zj)) {
        scratch.flagged[j] = 1;
        flag(j);
        continue;
      }
      if (detail::wellExposed(zj, levels_, channels_)) return j;
    }
    return -1;
  }

  const GridCodes& cells_;
  const Agreement& agreement_;
  const SensorLevels& levels_;
  const std::vector<std::size_t>& order_;
  const std::vector<int> toe_;
  std::vector<int> rank_;
  int ref_, frames_, channels_, top_;
};

// Cleaning and feathering, sized to the image: r = 2 px per 256 px of the short side, on the
// detection grid (r / step of its cells), the masks then scaled up to the frames' size.
struct Feathering {
  int r;
  cv::Mat disc;
  Feathering(int width, int height, const DetectionGrid& grid) {
    const int scale = std::max(1, static_cast<int>(std::lround(std::min(width, height) / 256.0)));
    r = std::max(1, 2 * scale / grid.step);
    disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1});
  }
};

// One piece of a frame's mask: a group of opened cells closed, its feathering, in its box.
struct MaskPiece {
  cv::Rect roi;
  cv::Mat mask;  // the cleaned mask, 255 inside, and its feathering, as max(feathered, mask)
};

// Frame j's group of opened cells, closed, dilated and blurred in `roi` (see below); adds to
// `moved` the well-exposed cells the closed mask covers.
MaskPiece featherGroup(const std::vector<cv::Point>& group, const cv::Rect& roi, int j,
                       const GridCodes& cells, const DetectionGrid& grid,
                       const SensorLevels& levels, int channels, const Feathering& f,
                       std::size_t& moved) {
  const int r = f.r;
  cv::Mat m = cv::Mat::zeros(roi.size(),
                             CV_8U);  // its own buffer: filters would read a parent past an ROI
  for (const cv::Point& p : group) m.at<std::uint8_t>(p.y - roi.y, p.x - roi.x) = 255;
  cv::morphologyEx(m, m, cv::MORPH_CLOSE, f.disc, {-1, -1}, 1, cv::BORDER_REPLICATE);
  // The share of the frame's measurements (well-exposed pixels) left out: motion over pixels
  // the merge would not use anyway (clipped, or a scan's blank border) changes nothing.
  std::array<uint16_t, detail::kMaxPixelChannels> z;
  for (int y = 0; y < roi.height; ++y)
    for (int x = 0; x < roi.width; ++x) {
      if (!m.at<std::uint8_t>(y, x)) continue;
      const std::size_t cell = static_cast<std::size_t>(roi.y + y) * grid.width + (roi.x + x);
      if (!cells.covered(j, cell)) continue;
      cells.load(j, cell, z.data());
      moved += detail::wellExposed(z.data(), levels, channels);
    }
  // Dilated by r then blurred over r: the cleaned mask stays at 255 (the frame is left out
  // entirely where it saw the object) and the weight returns over 2r pixels outside it.
  cv::Mat feathered;
  cv::dilate(m, feathered, f.disc, {-1, -1}, 1, cv::BORDER_REPLICATE);
  cv::GaussianBlur(feathered, feathered, {2 * r + 1, 2 * r + 1}, 0.5 * r, 0.5 * r,
                   cv::BORDER_REPLICATE);
  cv::max(feathered, m, m);  // exactly 255 on the cleaned mask, whatever the blur rounds to
  return {roi, m};
}

// Frame j's mask (width x height, one byte per pixel) from its opened cells; returns the
// well-exposed cells the cleaned mask covers.
std::size_t frameMask(const std::vector<cv::Point>& opened, int j, const GridCodes& cells,
                      const DetectionGrid& grid, const SensorLevels& levels, int channels,
                      int width, int height, const Feathering& f, std::vector<std::uint8_t>& mask) {
  // The closing, the dilation and the blur reach at most r cells each beyond what they are
  // given. So each group of opened cells farther than 2 (3r + 2) from every other is worked on
  // alone, in its box grown by 3r + 2 (zero beyond it and at its edges, so that replicated
  // borders read what the whole grid would): no operation there sees another group's cells or
  // results, and each gives exactly what it would give on the whole grid, where the rest stays 0.
  const int margin = 3 * f.r + 2;
  std::vector<MaskPiece> pieces;
  std::size_t moved = 0;
  for (const std::vector<cv::Point>& group : separateGroups(opened, 2 * margin + 1)) {
    const cv::Rect box = cv::boundingRect(group);
    const cv::Rect roi =
        cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
        cv::Rect(0, 0, grid.width, grid.height);
    pieces.push_back(featherGroup(group, roi, j, cells, grid, levels, channels, f, moved));
  }
  mask.assign(static_cast<std::size_t>(width) * height, 0);
  cv::Mat out(height, width, CV_8U, mask.data());
  cv::Mat onGrid = grid.step == 1 ? out : cv::Mat::zeros(grid.height, grid.width, CV_8U);
  for (const MaskPiece& piece : pieces) {
    cv::Mat part = onGrid(piece.roi);
    cv::max(part, piece.mask, part);  // boxes may overlap; what each holds does not
  }
  if (grid.step > 1) cv::resize(onGrid, out, out.size(), 0, 0, cv::INTER_LINEAR);
  return moved;
}

// Where the reference (ref) holds only a bound and every frame that measures the pixel saw
// something else (its mask at 255), the merge falls back on the bound: the count of such pixels.
std::uint64_t countNoConsistentSource(const Bracket& bracket, const FrameMasks& masks,
                                      const SensorLevels& levels, int ref, int threads) {
  const int frames = static_cast<int>(bracket.size());
  const int channels = bracket.channels(), width = bracket.width(), height = bracket.height();
  std::vector<std::uint64_t> rowCounts(height, 0);
  detail::parallelFor(height, threads, [&](int y) {
    // Only a pixel that some frame leaves out entirely (255) can lack a consistent source: rows
    // with none (nearly all, and every row of a still frame) are skipped without reading a code.
    const std::size_t rowStart = static_cast<std::size_t>(y) * width;
    bool anyFull = false;
    for (int j = 0; j < frames && !anyFull; ++j) {
      const std::vector<std::uint8_t>& m = masks[j];
      anyFull = !m.empty() && std::find(m.begin() + rowStart, m.begin() + rowStart + width, 255) !=
                                  m.begin() + rowStart + width;
    }
    if (!anyFull) return;
    std::uint64_t count = 0;
    for (std::size_t p = rowStart; p < rowStart + width; ++p) {
      if (!bracket.covered(ref, p) ||
          detail::wellExposed(detail::PixelCodes(bracket.images[ref], p, channels).data(), levels,
                              channels))
        continue;
      bool measured = false, consistent = false;
      for (int j = 0; j < frames && !consistent; ++j) {
        if (j == ref || !bracket.covered(j, p) ||
            !detail::wellExposed(detail::PixelCodes(bracket.images[j], p, channels).data(), levels,
                                 channels))
          continue;
        measured = true;
        consistent = masks[j].empty() || masks[j][p] < 255;
      }
      count += measured && !consistent;
    }
    rowCounts[y] = count;
  });
  std::uint64_t total = 0;
  for (std::uint64_t c : rowCounts) total += c;
  return total;
}

}  // namespace

DeghostResult detectMotion(const Bracket& bracket, const ResponseCurve& curve,
                           const SensorLevels& levels, const DeghostOptions& options,
                           const std::vector<double>& exposures, int threads) {
  validateBracket(bracket);
  checkCurve(bracket, curve);
  const int frames = static_cast<int>(bracket.size());
  if (!exposures.empty() && exposures.size() != bracket.size())
    throw Error("deghosting: " + std::to_string(exposures.size()) + " exposures for " +
                std::to_string(frames) + " images");
  const std::vector<double>& times = exposures.empty() ? bracket.exposures : exposures;
  if (options.reference >= frames)
    throw Error("deghosting: reference exposure " + std::to_string(options.reference) +
                " is not in the bracket (0 .. " + std::to_string(frames - 1) + ")");
  if (!(options.k > 0)) throw Error("deghosting: the threshold k must be positive");
  DeghostResult result;
  const DetectionGrid grid(bracket.width(), bracket.height());
  const GridCodes cells(bracket, grid, threads);
  // Each frame's well-exposed cells: for choosing the reference, and for the share of a frame's
  // measurements that motion leaves out (counted when first needed).
  std::vector<std::uint64_t> wellExposedCells;
  if (options.reference < 0) wellExposedCells = countWellExposed(cells, levels, frames, threads);
  result.reference =
      options.reference >= 0 ? options.reference : chooseReferenceFrom(times, wellExposedCells);
  // One table of predictions for the noise model and the detection.
  const Response response(curve, times);
  result.noise = estimateNoiseOn(bracket, grid, cells, response, levels, result.reference, threads);
  const int ref = result.reference;
  const int channels = bracket.channels(), width = bracket.width(), height = bracket.height();
  const std::vector<std::size_t> order = byExposure(times);
  const Agreement agreement(response, result.noise, levels, options.k, frames, channels,
                            bracket.maxCode(), threads);
  const CellTest testCell(cells, agreement, levels, order, ref, frames, channels,
                          bracket.maxCode());
  // Only what survives the opening (a 3 x 3 erosion, then a 3 x 3 dilation) is motion: every
  // frame's opening at once through detail::openedCells, which tests the cells on a lattice of
  // a ninth of the grid first and then only round the lattice cells some frame flagged (exactly
  // what the opening of the whole grid's flags would keep). The rest of the grid is never read,
  // and no frame-sized mask is made for a frame that did not move.
  const std::vector<std::vector<cv::Point>> opened = detail::openedCells(
      grid.width, grid.height, frames,
      [&](int x, int y, std::uint8_t* flags) {
        thread_local CellTest::Scratch scratch;
        scratch.codes.resize(static_cast<std::size_t>(frames) * channels);
        scratch.measured.resize(frames);
        scratch.flagged.resize(frames);
        testCell(scratch, static_cast<std::size_t>(y) * grid.width + x,
                 [&](int j) { flags[j] = 1; });
      },
      threads);

  const Feathering feathering(width, height, grid);
  // A frame with no motion keeps an empty mask (the merge reads it as all 0): a static bracket
  // of phone frames would otherwise carry one more byte per pixel per frame.
  result.masks.assign(frames, {});
  result.motionFraction.assign(frames, 0.0);
  for (int j = 0; j < frames; ++j) {
    if (j == ref || opened[j].empty())
      continue;  // no motion: an empty mask, none of the frame left out
    if (wellExposedCells.empty())
      wellExposedCells = countWellExposed(cells, levels, frames, threads);
    const std::size_t moved = frameMask(opened[j], j, cells, grid, levels, channels, width, height,
                                        feathering, result.masks[j]);
    const std::uint64_t measured = wellExposedCells[j];
    result.motionFraction[j] =
        measured ? static_cast<double>(moved) / static_cast<double>(measured) : 0.0;
  }

  // Only a full mask can say "something else": with none, every measured pixel has a
  // consistent source.
  bool anyMask = false;
  for (const auto& m : result.masks) anyMask |= !m.empty();
  if (anyMask)
    result.noConsistentSource =
        countNoConsistentSource(bracket, result.masks, levels, ref, threads);
  return result;
}

}  // namespace probe
