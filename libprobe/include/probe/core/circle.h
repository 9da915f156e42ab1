// A circle in pixel coordinates, the one geometric shape the layers below the layouts share:
// finding a mirror ball (ball/) measures one, and a layout's geometry (layout/directions.h) holds
// one as an angular map's or mirror ball's disc.
#pragma once

namespace probe {

// A circle in pixel coordinates: a mirror ball's outline, or the disc of an angular map.
struct Circle {
  double cx = 0, cy = 0, radius = 0;
};

}  // namespace probe
