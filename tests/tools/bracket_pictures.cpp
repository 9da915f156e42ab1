// bracket_pictures DATA_DIR OUT_DIR: the before/after pictures of the README's section on real
// brackets, made by the library on the shared data:
//  - bracket-deghost.jpg: sculpture_garden merged plainly (people as semi-transparent ghosts)
//    beside the deghosted merge;
//  - bracket-align.jpg: that deghosted scene photographed hand-held by the simulator (shifts up
//    to 3 % of the width, up to 2 degrees of roll), merged after a translation-only alignment
//    (findShifts, the former --align) beside the registered one (--align), a detail at 2x.
// Each merge is exposed so that its median luminance sits at mid grey (0.18), tone mapped with
// ACES, sRGB encoded, scaled with OpenCV and written as JPEG.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "probe/assemble/assemble.h"
#include "probe/core/image_io.h"
#include "probe/core/stats.h"
#include "probe/display/tonemap.h"
#include "probe/simulate/simulate.h"

namespace fs = std::filesystem;
using namespace probe;

namespace {

// The radiance map as display-referred 0..1 RGB at `exposure` stops, ACES, sRGB.
cv::Mat displayed(const Image& radiance, double exposure) {
  cv::Mat out(radiance.height, radiance.width, CV_32FC3);
  display::ToneMapParams params;
  params.exposureStops = static_cast<float>(exposure);
  for (int y = 0; y < radiance.height; ++y)
    for (int x = 0; x < radiance.width; ++x) {
      const float* p = radiance.pixel(x, y);
      const glm::vec3 c = display::displayEncode(
          display::applyToneMap(display::ToneMap::Aces, params, glm::vec3(p[0], p[1], p[2])));
      out.at<cv::Vec3f>(y, x) = cv::Vec3f(c.x, c.y, c.z);
    }
  return out;
}

double meteredExposure(const Image& radiance) {
  const LuminanceStats stats = luminanceStats(radiance);
  return stats.median > 0 ? std::log2(0.18 / stats.median) : 0.0;
}

// Pictures side by side, each scaled to `width`, a white gap between, written as JPEG.
void sideBySide(const std::vector<cv::Mat>& pictures, int width, const fs::path& path) {
  std::vector<cv::Mat> scaled;
  for (const cv::Mat& p : pictures) {
    cv::Mat s;
    cv::resize(p, s,
               cv::Size(width, static_cast<int>(std::lround(p.rows * double(width) / p.cols))), 0,
               0, cv::INTER_AREA);
    scaled.push_back(s);
  }
  const int gap = 8;
  const int w =
      static_cast<int>(scaled.size()) * width + (static_cast<int>(scaled.size()) - 1) * gap;
  Image out(w, scaled.front().rows, 3);
  std::fill(out.pixels.begin(), out.pixels.end(), 1.0f);
  for (std::size_t k = 0; k < scaled.size(); ++k)
    for (int y = 0; y < scaled[k].rows; ++y)
      for (int x = 0; x < width; ++x) {
        const cv::Vec3f c = scaled[k].at<cv::Vec3f>(y, x);
        float* o = out.pixel(static_cast<int>(k) * (width + gap) + x, y);
        o[0] = c[0], o[1] = c[1], o[2] = c[2];
      }
  WriteOptions write;
  write.jpegQuality = 90;
  writeImage(path, out, write);  // already display-encoded: written as 0..1 codes
  std::printf("wrote %s (%d x %d)\n", path.string().c_str(), out.width, out.height);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: bracket_pictures DATA_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path data = argv[1], out = argv[2];
  try {
    // Deghosting: the people walking through sculpture_garden.
    const fs::path list = data / "brackets/sculpture_garden/exposures.txt";
    AssembleOptions plainOptions, deghostOptions;
    deghostOptions.deghost = true;
    const Bracket garden = loadBracketFromList(list);
    const AssembleResult plain = assemble(garden, plainOptions);
    const AssembleResult deghosted = assemble(garden, deghostOptions);
    const double exposure = meteredExposure(deghosted.radiance);
    sideBySide({displayed(plain.radiance, exposure), displayed(deghosted.radiance, exposure)}, 512,
               out / "bracket-deghost.jpg");

    // Hand-held: the deghosted scene shaken by the simulator.
    SimulateOptions shake;
    shake.stops = {-2, 0, 2};
    shake.seed = 3;
    shake.shake.maxShift = 0.03;
    shake.shake.maxRollDegrees = 2;
    shake.shake.maxScale = 0.003;
    const SimulatedBracket shaken =
        simulateBracket(deghosted.radiance, loadDorfCurves(data / "crf")[50], shake);
    Bracket shifted = shaken.bracket;
    applyShifts(shifted, findShifts(shifted));
    const AssembleResult byShift = assemble(shifted, AssembleOptions{});
    AssembleOptions align;
    align.align = true;
    const AssembleResult byRegistration = assemble(shaken.bracket, align);
    // A detail: the statue, the bench and the people on it, 2x.
    const cv::Rect detail(300, 400, 320, 225);
    const double handHeld = meteredExposure(byRegistration.radiance);  // the simulator's own scale
    auto zoom = [&](const Image& radiance) {
      cv::Mat crop = displayed(radiance, handHeld)(detail).clone(), big;
      cv::resize(crop, big, cv::Size(2 * detail.width, 2 * detail.height), 0, 0, cv::INTER_NEAREST);
      return big;
    };
    sideBySide({zoom(byShift.radiance), zoom(byRegistration.radiance)}, 512,
               out / "bracket-align.jpg");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bracket_pictures: %s\n", e.what());
    return 1;
  }
  return 0;
}
