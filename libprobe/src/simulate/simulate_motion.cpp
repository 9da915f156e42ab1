// Brackets of a scene that moves while it is shot: people, cars and flickering leaves over a
// still background, with the truth (the reference frame's scene) and per-frame motion masks, so
// that deghosting can be measured (simulate.h: simulateMotionBracket).
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "probe/core/error.h"
#include "probe/core/stats.h"
#include "probe/simulate/simulate.h"
#include "simulate_detail.h"

namespace probe {
namespace {

// Uniform deviates from mt19937's raw output: the same on every standard library (the
// <random> distributions are not).
class Uniform {
 public:
  explicit Uniform(std::uint32_t seed) : rng_(seed) {}
  double operator()(double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng_()) + 0.5) / 4294967296.0;
  }

 private:
  std::mt19937 rng_;
};

enum class Kind { Person, Car };

struct Mover {
  Kind kind;
  double x0 = 0, y = 0;          // centre in the reference frame, pixels
  double width = 0, height = 0;  // pixels
  double speed = 0;              // pixels per frame, signed
  float colour[3] = {};          // radiance
};

// Albedo x lighting: the object reflects the scene's typical light.
void pickColour(Uniform& u, double light, float* colour) {
  const double albedo = u(0.08, 0.7);
  for (int c = 0; c < 3; ++c) colour[c] = static_cast<float>(albedo * u(0.7, 1.3) * light);
}

// How much of the object's colour a pixel at (dx, dy) from its centre shows: 0 outside, the
// shading factor inside (windows and wheels darker, a little texture so it is not flat).
double coverage(const Mover& m, double dx, double dy) {
  const double u = dx / m.width, v = dy / m.height;  // -0.5 .. 0.5 inside the box
  if (std::abs(u) > 0.5 || std::abs(v) > 0.5) return 0;
  const double texture = 1.0 + 0.15 * std::sin(0.9 * dx + 0.4 * dy);
  if (m.kind == Kind::Person) {
    // A head (a disc a fifth of the height across) over a body the box's width.
    const double headRadius = 0.1 * m.height, hx = dx, hy = dy + 0.4 * m.height;
    if (hx * hx + hy * hy <= headRadius * headRadius) return 0.9 * texture;
    return v > -0.3 ? texture : 0;
  }
  // A car: body in the lower 55 %, cabin (dark windows) over the middle 60 % above it, wheels.
  if (v > -0.05) {
    for (const double wheel : {-0.3, 0.3}) {
      const double wx = (u - wheel) * m.width, wy = (v - 0.4) * m.height,
                   r = 0.12 * m.height + 0.04 * m.width;
      if (wx * wx + wy * wy <= r * r) return 0.15;
    }
    return texture;
  }
  if (std::abs(u) < 0.3) return std::abs(u) < 0.27 && v > -0.45 ? 0.3 : texture;
  return 0;
}

}  // namespace

SimulatedBracket simulateMotionBracket(const Image& radiance, const CameraCurve& camera,
                                       const SimulateOptions& options,
                                       const MotionOptions& motion) {
  detail::checkSimulateOptions(radiance, options);
  const int frames = static_cast<int>(options.stops.size());
  if (motion.reference >= frames)
    throw Error("simulate: reference frame " + std::to_string(motion.reference) + " of " +
                std::to_string(frames) + " frames (0 .. " + std::to_string(frames - 1) + ")");
  if (motion.people < 0 || motion.cars < 0 || motion.leaves < 0 || !(motion.brightness > 0))
    throw Error("simulate: motion needs non-negative counts and a positive brightness");
  const int ref = motion.reference >= 0 ? motion.reference : frames / 2;
  const int width = radiance.width, height = radiance.height, channels = radiance.channels;
  SimulatedBracket result;
  result.reference = ref;
  result.scale = detail::simulationScale(radiance, options);
  const double light = 2.0 * std::max(luminanceStats(radiance).median, 1e-6) * motion.brightness;

  Uniform u(options.seed * 2654435761u + 12345u);
  std::vector<Mover> movers;
  for (int i = 0; i < motion.people + motion.cars; ++i) {
    Mover m;
    m.kind = i < motion.people ? Kind::Person : Kind::Car;
    if (m.kind == Kind::Person) {
      m.height = height / 3.0;
      m.width = m.height / 8.0 + 2.0;
    } else {
      m.width = width / 4.0;
      m.height = height / 8.0;
    }
    m.x0 = u(0, width);
    // Lower half (the ground of a lat-long image), standing on it.
    m.y = u(0.55, 0.8) * height;
    // More than its width per frame: the copies do not overlap.
    m.speed = (u(0, 1) < 0.5 ? -1 : 1) * u(1.3, 1.8) * m.width;
    pickColour(u, light, m.colour);
    movers.push_back(m);
  }
  struct Patch {
    double x, y, radius;
  };
  std::vector<Patch> patches;
  for (int i = 0; i < motion.leaves; ++i)
    patches.push_back({u(0, width), u(0.15, 0.5) * height, height / 24.0});

  auto sceneOf = [&](int j) {
    Image scene = radiance;
    scene.attributes = {};
    // Leaves: each 3x3-pixel cell of a patch catches the light differently in each frame.
    for (std::size_t i = 0; i < patches.size(); ++i) {
      const Patch& leaf = patches[i];
      Uniform flicker(options.seed * 7919u + static_cast<std::uint32_t>(j) * 31u +
                      static_cast<std::uint32_t>(i) * 1009u + 7u);
      const int r = static_cast<int>(std::ceil(leaf.radius));
      const int cells = (2 * r) / 3 + 1;
      std::vector<double> factor(static_cast<std::size_t>(cells) * cells);
      for (double& f : factor) f = std::exp(0.3 * flicker(-1.7, 1.7));
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          if (dx * dx + dy * dy > leaf.radius * leaf.radius) continue;
          const int x = ((static_cast<int>(leaf.x) + dx) % width + width) % width;
          const int y = static_cast<int>(leaf.y) + dy;
          if (y < 0 || y >= height) continue;
          const double f = factor[static_cast<std::size_t>((dy + r) / 3) * cells + (dx + r) / 3];
          for (int c = 0; c < std::min(channels, 3); ++c)
            scene.at(x, y, c) = static_cast<float>(scene.at(x, y, c) * f);
        }
    }
    for (const Mover& m : movers) {
      const double cx = m.x0 + m.speed * (j - ref);
      const int x0 = static_cast<int>(std::floor(cx - 0.5 * m.width)),
                x1 = static_cast<int>(std::ceil(cx + 0.5 * m.width));
      const int y0 = std::max(0, static_cast<int>(std::floor(m.y - 0.5 * m.height)));
      const int y1 = std::min(height - 1, static_cast<int>(std::ceil(m.y + 0.5 * m.height)));
      for (int y = y0; y <= y1; ++y)
        for (int xs = x0; xs <= x1; ++xs) {
          const double shade = coverage(m, xs + 0.5 - cx, y + 0.5 - m.y);
          if (shade <= 0) continue;
          const int x = (xs % width + width) % width;  // crossing the frame's edge wraps around
          for (int c = 0; c < std::min(channels, 3); ++c)
            scene.at(x, y, c) = static_cast<float>(m.colour[c] * shade);
        }
    }
    return scene;
  };

  for (int j = 0; j < frames; ++j) result.scenes.push_back(sceneOf(j));
  if (motion.frozen)
    for (int j = 0; j < frames; ++j)
      if (j != ref) result.scenes[j] = result.scenes[ref];
  const Image& truth = result.scenes[ref];
  for (int j = 0; j < frames; ++j) {
    std::vector<std::uint8_t> mask(truth.pixelCount(), 0);
    const Image& scene = result.scenes[j];
    for (std::size_t p = 0; p < mask.size(); ++p)
      for (int c = 0; c < std::min(channels, 3); ++c) {
        const float a = scene.pixels[p * channels + c], b = truth.pixels[p * channels + c];
        if (std::abs(a - b) > 0.02f * std::max(std::abs(a), std::abs(b))) mask[p] = 1;
      }
    result.motion.push_back(std::move(mask));
    detail::addFrame(
        result,
        detail::photograph(scene, camera, options, static_cast<std::size_t>(j), result.scale),
        options, static_cast<std::size_t>(j));
  }
  result.bracket.exposureSource = "times";
  result.truth.assign(result.bracket.size(), Homography{});  // a tripod: no shake
  validateBracket(result.bracket);
  return result;
}

}  // namespace probe
