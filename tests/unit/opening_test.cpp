// detail::openedCells (libprobe/src/assemble/opening.h): the 3 x 3 opening that deghosting
// computes only round a lattice of a ninth of the cells must be exactly cv::morphologyEx's
// opening of the whole mask, edges and corners included, for every layer at once.
#include "assemble/opening.h"

#include <gtest/gtest.h>

#include <atomic>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace probe {
namespace {

// The layers' opened masks by openedCells, as images, and how many cells it tested.
std::vector<cv::Mat> openedByLattice(const std::vector<cv::Mat>& masks, std::size_t& tests) {
  const int width = masks[0].cols, height = masks[0].rows, layers = static_cast<int>(masks.size());
  std::atomic<std::size_t> calls{0};
  const auto kept = detail::openedCells(
      width, height, layers,
      [&](int x, int y, std::uint8_t* flags) {
        ++calls;
        for (int k = 0; k < layers; ++k) flags[k] = masks[k].at<std::uint8_t>(y, x) != 0;
      },
      2);
  tests = calls;
  std::vector<cv::Mat> out;
  for (int k = 0; k < layers; ++k) {
    cv::Mat m = cv::Mat::zeros(height, width, CV_8U);
    for (const cv::Point& p : kept[k]) m.at<std::uint8_t>(p) = 255;
    out.push_back(m);
  }
  return out;
}

TEST(OpenedCells, AreOpenCVsOpeningOfTheWholeMask) {
  std::mt19937 rng(26);
  const cv::Mat rect = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  int cases = 0;
  for (int height = 1; height <= 14; ++height)
    for (int width = 1; width <= 14; ++width)
      for (const double density : {0.3, 0.7, 0.9}) {
        std::bernoulli_distribution on(density);
        std::vector<cv::Mat> masks;
        for (int k = 0; k < 3; ++k) {
          cv::Mat m(height, width, CV_8U);
          for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) m.at<std::uint8_t>(y, x) = on(rng) ? 255 : 0;
          masks.push_back(m);
        }
        std::size_t tests = 0;
        const std::vector<cv::Mat> mine = openedByLattice(masks, tests);
        for (int k = 0; k < 3; ++k) {
          cv::Mat reference;
          cv::morphologyEx(masks[k], reference, cv::MORPH_OPEN, rect);
          ASSERT_EQ(cv::countNonZero(mine[k] != reference), 0)
              << width << " x " << height << ", density " << density << ", layer " << k
              << "\nmask\n"
              << masks[k] << "\nOpenCV\n"
              << reference << "\nlattice\n"
              << mine[k];
        }
        ++cases;
      }
  EXPECT_EQ(cases, 14 * 14 * 3);
}

TEST(OpenedCells, AStillMaskIsTestedOnlyOnTheLattice) {
  // Isolated cells (noise beyond the threshold) open to nothing, and cost the lattice and the
  // patches round the lattice cells they fall on.
  const int width = 300, height = 200;
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8U);
  for (int y = 0; y < height; y += 7)
    for (int x = 0; x < width; x += 11) mask.at<std::uint8_t>(y, x) = 255;
  std::size_t tests = 0;
  const std::vector<cv::Mat> mine = openedByLattice({mask}, tests);
  EXPECT_EQ(cv::countNonZero(mine[0]), 0);
  std::size_t lattice = 0, seeds = 0;  // lattice cells, and those the mask holds on
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (detail::onOpeningLattice(x, width) && detail::onOpeningLattice(y, height)) {
        ++lattice;
        seeds += mask.at<std::uint8_t>(y, x) != 0;
      }
  EXPECT_LE(tests, lattice + 25 * seeds) << "of " << width * height << " cells";
  EXPECT_LT(static_cast<double>(tests), 0.2 * width * height);
  // A solid block is found whole, with the opening's exact edges.
  cv::Mat block = cv::Mat::zeros(height, width, CV_8U);
  block(cv::Rect(40, 50, 17, 9)).setTo(255);
  block.at<std::uint8_t>(55, 60) = 255;  // a single cell beside it: opened away
  const std::vector<cv::Mat> found = openedByLattice({block}, tests);
  cv::Mat reference;
  cv::morphologyEx(block, reference, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  EXPECT_EQ(cv::countNonZero(found[0] != reference), 0);
  EXPECT_EQ(cv::countNonZero(found[0]), 17 * 9);
}

}  // namespace
}  // namespace probe
