// One headless GL context and renderer for a whole test program, and the three-part image
// comparison (per-value threshold, allowed fraction over it, hard cap) of OpenImageIO's tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

#include "preview/gl/headless_context.h"
#include "preview/renderer.h"
#include "probe/core/image.h"

namespace probe::test {

// A context or renderer that cannot start fails every test with the reason (GoogleTest would
// otherwise skip the suite, and ctest count the skipped tests as passed).
class GlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!context_ && startError_.empty()) {
      try {
        context_ = std::make_unique<preview::gl::HeadlessContext>();
        renderer_ = std::make_unique<preview::Renderer>();
        std::printf("GL: %s (%s)\n", preview::gl::describeCurrentContext().c_str(),
                    context_->platform().c_str());
      } catch (const std::exception& e) {
        startError_ = e.what();
        renderer_.reset();
        context_.reset();
      }
    }
  }
  void SetUp() override {
    if (!renderer_) FAIL() << "the GL fixture could not start: " << startError_;
  }
  preview::Renderer& renderer() { return *renderer_; }

 private:
  static inline std::unique_ptr<preview::gl::HeadlessContext> context_;
  static inline std::unique_ptr<preview::Renderer> renderer_;
  static inline std::string startError_;
};

struct ImageDifference {
  std::size_t compared = 0, over = 0;
  double worst = 0, mean = 0;
  int worstX = -1, worstY = -1, worstC = -1;
  std::string describe() const {
    std::ostringstream s;
    s << "compared " << compared << " values, " << over << " over the threshold ("
      << (compared ? 100.0 * static_cast<double>(over) / static_cast<double>(compared) : 0.0)
      << " %), worst " << worst << " at (" << worstX << ", " << worstY << ") channel " << worstC
      << ", mean " << mean;
    return s.str();
  }
};

// |a - b| per value over the pixels where `use(x, y)` holds.
inline ImageDifference compareImages(const Image& a, const Image& b, double threshold,
                                     const std::function<bool(int, int)>& use = {}) {
  ImageDifference d;
  double sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (use && !use(x, y)) continue;
      for (int c = 0; c < 3; ++c) {
        const double e = std::abs(static_cast<double>(a.at(x, y, c)) - b.at(x, y, c));
        ++d.compared;
        sum += e;
        if (e > threshold) ++d.over;
        if (!(e <= d.worst)) {
          d.worst = e;
          d.worstX = x;
          d.worstY = y;
          d.worstC = c;
        }
      }
    }
  d.mean = d.compared ? sum / static_cast<double>(d.compared) : 0;
  return d;
}

// The three-part rule: at most `fraction` of the values above `threshold`, none above `cap`.
#define EXPECT_IMAGES_CLOSE(diff, threshold, fraction, cap)                                \
  do {                                                                                     \
    const auto& d_ = (diff);                                                               \
    EXPECT_GT(d_.compared, 0u);                                                            \
    EXPECT_LE(static_cast<double>(d_.over), (fraction) * static_cast<double>(d_.compared)) \
        << "threshold " << (threshold) << ": " << d_.describe();                           \
    EXPECT_LE(d_.worst, (cap)) << d_.describe();                                           \
  } while (0)

}  // namespace probe::test
