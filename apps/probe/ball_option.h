// --ball, --ball-distance and --ball-reflectance, shared by the commands that read a mirror-ball
// photo (convert, render, preview): the ball's circle, its camera and its reflectance
// (ProbeLoadOptions in probe/layout/probe_file.h says what each defaults to).
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "number_list.h"
#include "probe/core/error.h"
#include "probe/layout/probe_file.h"

namespace probe::cli {

struct BallOption {
  std::string circle;  // --ball cx,cy,r (or auto)
  double distance = 0;
  bool distanceGiven = false;
  double reflectance = kPolishedSteelReflectance;
  bool reflectanceGiven = false;

  // `output`: the command can write a mirror ball too (convert), which --ball-distance describes.
  void add(CLI::App& cmd, bool output) {
    cmd.add_option(
        "--ball", circle,
        "Mirror ball's circle in the image: cx,cy,r in pixels (default: the file's probe:ball, the "
        "inscribed circle of a square image, else found)");
    cmd.add_option("--ball-distance", distance,
                   std::string("Mirror ball: the camera's distance from the ball's centre in ball "
                               "diameters, for the "
                               "exact (perspective) map of ") +
                       (output ? "input and output balls" : "the photo") +
                       " (default: the file's probe:ballDistance, else from the photo's EXIF focal "
                       "length and the "
                       "ball's size, else orthographic; 0: orthographic)")
        ->each([this](const std::string&) { distanceGiven = true; });
    cmd.add_option("--ball-reflectance", reflectance,
                   "Mirror ball input: the ball's reflectance, divided out with Schlick's Fresnel "
                   "rise to 1 at the "
                   "rim (about 0.6 for polished steel; 1: no correction)")
        ->capture_default_str()
        ->each([this](const std::string&) { reflectanceGiven = true; });
  }

  bool given() const { return !circle.empty() || distanceGiven || reflectanceGiven; }

  // Checked before anything is read or written; sets the load options.
  void apply(ProbeLoadOptions& load) const {
    if (!circle.empty() && circle != "auto") {
      const std::vector<double> b = parseNumberList("--ball", circle, "450,450,440", 3);
      load.ball = Circle{b[0], b[1], b[2]};
    }
    if (distanceGiven && distance != 0 && !(distance > 0.5 && distance <= 1e6))
      throw Error("--ball-distance " + numberText(distance) +
                  ": the camera is more than 0.5 ball diameters (outside the ball) and at most 1e6 "
                  "from its centre");
    if (!(reflectance > 0 && reflectance <= 1))
      throw Error("--ball-reflectance " + numberText(reflectance) +
                  ": the reflectance is above 0 and at most 1 (polished steel about 0.6; 1: no "
                  "correction)");
    if (distanceGiven) load.ballDistance = distance;
    if (reflectanceGiven) load.ballReflectance = reflectance;
  }
};

}  // namespace probe::cli
