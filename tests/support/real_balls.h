// The real chrome-ball photographs of ../shared/data/real-balls (issue 26): each file's circle as
// measured by hand on its rim (circles.csv), shared by tests/unit/find_ball_test.cpp and
// tests/bench/find_ball_bench.cpp. circles.csv puts the origin at the centre of the top-left
// pixel (OpenCV's convention); probe puts it at the pixel's corner, so 0.5 is added here.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "paths.h"
#include "probe/layout/directions.h"

namespace probe::test {

struct RealBall {
  std::string file;    // relative to real-balls/, e.g. "olapietka-livingroom/raw1.jpg"
  Circle truth;        // probe's convention (pixel centres at i + 0.5)
  double seconds = 0;  // 0: unknown
  std::filesystem::path path() const { return sharedData() / "real-balls" / file; }
  std::string set() const { return file.substr(0, file.find('/')); }
};

// Issue 26's bar for a ball found in a real photograph: 1.5 % of the measured radius and 4 px of
// its centre (the measurement's own uncertainty is 1 to 2 px, measuredUncertaintyPx).
constexpr double kRealRadiusTol = 0.015;
constexpr double kRealCentreTolPx = 4.0;

// The README's uncertainty of the measured circles, per set: 1.5 px for the living room, 2 px for
// the gazing ball and tokyo, 1 px for the room.
inline double measuredUncertaintyPx(const RealBall& b) {
  if (b.set() == "olapietka-livingroom") return 1.5;
  if (b.file.find("room.jpg") != std::string::npos) return 1.0;
  return 2.0;
}

inline std::vector<RealBall> realBalls() {
  const std::filesystem::path csv = sharedData() / "real-balls/circles.csv";
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv.string() + ": cannot be read");
  std::vector<RealBall> balls;
  std::string line;
  std::getline(in, line);  // header: file,cx,cy,r,exposure_s
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream s(line);
    std::string file, cx, cy, r, t;
    std::getline(s, file, ',');
    std::getline(s, cx, ',');
    std::getline(s, cy, ',');
    std::getline(s, r, ',');
    std::getline(s, t, ',');
    RealBall b;
    b.file = file;
    b.truth = {std::stod(cx) + 0.5, std::stod(cy) + 0.5, std::stod(r)};
    b.seconds = t.empty() ? 0.0 : std::stod(t);
    balls.push_back(b);
  }
  if (balls.empty()) throw std::runtime_error(csv.string() + ": no circles");
  return balls;
}

// The empty scenes beside them: photographs with no ball.
inline std::vector<std::filesystem::path> realBallFreePhotos() {
  return {sharedData() / "real-balls/olapietka-livingroom/raw0.jpg",
          sharedData() / "real-balls/byeongkyupark-gazingball/empty.jpg"};
}

}  // namespace probe::test
