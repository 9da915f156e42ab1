// The camera of a mirror-ball photo: how far it stood from the ball, for the perspective unwrap
// (LayoutGeometry::ballDistance; directions.h states the model).
#pragma once

#include <optional>
#include <string>

#include "probe/core/attributes.h"
#include "probe/core/circle.h"

namespace probe {

struct BallDistance {
  double diameters = 0;  // camera to ball centre, in ball diameters
  std::string source;    // how it was found: "EXIF focal length 50 mm, 35 mm equivalent"
};

// The camera's distance from the ball's angular size: a pinhole camera of focal length f pixels
// sees a ball L radii away as a circle of radius f / sqrt(L^2 - 1) pixels, so
// L = sqrt(1 + (f / r)^2).
double ballDistanceFromFocal(double focalPixels, double ballRadiusPixels);

// The distance from a photo's EXIF focal length, for a photo of width x height pixels holding the
// ball `circle`: the focal length with the sensor's resolution (Exif:FocalLength and
// Exif:FocalPlaneXResolution with its unit), else the 35 mm equivalent
// (Exif:FocalLengthIn35mmFilm, over the 43.27 mm diagonal of a 36 x 24 mm frame, against the
// original frame's diagonal in pixels: Exif:PixelXDimension / PixelYDimension where given, so a
// crop keeps its scale; a resized photo does not). Nothing when the file says neither.
std::optional<BallDistance> ballDistanceFromExif(const Attributes& attributes, int width,
                                                 int height, const Circle& circle);

}  // namespace probe
