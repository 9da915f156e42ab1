// A chrome ball in an HDR environment, photographed by a pinhole camera (simulate.h states the
// geometry). Units: the ball's radius is 1, the camera sits at the origin looking along +Z, the
// ball's centre at (0, 0, L). Ray tracing is exact (sphere intersection and mirror reflection);
// only the environment lookup is bilinear.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <glm/geometric.hpp>
#include <random>
#include <sstream>

#include "../core/bilinear.h"
#include "../core/parallel.h"
#include "probe/core/atomic_file.h"
#include "probe/core/error.h"
#include "probe/core/stats.h"
#include "simulate_detail.h"

namespace probe {
namespace {

constexpr double kPi = 3.14159265358979323846;

double uniform01(std::mt19937& rng) { return static_cast<double>(rng()) / 4294967296.0; }

// Bilinear RGB of a lat-long image in world direction d (unit), in the directions.h convention.
void latLong(const Image& env, const Vec3& d, float* rgb) {
  const double phi = std::atan2(d.x, -d.z), theta = std::asin(std::clamp(d.y, -1.0, 1.0));
  const double x = (phi / (2 * kPi) + 0.5) * env.width, y = (0.5 - theta / kPi) * env.height;
  float out[3];
  detail::bilinear<detail::Edge::LatLong>(env.pixels.data(), env.width, env.height, env.channels,
                                          std::clamp(x, 0.0, double(env.width)),
                                          std::clamp(y, 0.0, double(env.height)), out);
  for (int k = 0; k < 3; ++k) rgb[k] = std::isfinite(out[k]) && out[k] > 0 ? out[k] : 0.0f;
}

// The smallest t > 0 where o + t d (d unit) meets the sphere (centre c, radius r), or -1.
double hitSphere(const Vec3& o, const Vec3& d, const Vec3& c, double r) {
  const Vec3 oc = o - c;
  const double b = glm::dot(oc, d), q = glm::dot(oc, oc) - r * r;
  const double disc = b * b - q;
  if (disc < 0) return -1;
  const double s = std::sqrt(disc);
  if (-b - s > 1e-9) return -b - s;
  if (-b + s > 1e-9) return -b + s;
  return -1;
}

struct Shape {
  int kind;  // 0 rectangle, 1 disc, 2 bar (thin rotated rectangle)
  double x, y, a, b, cosAngle,
      sinAngle;  // centre, half sizes (ball radii on the image plane), rotation
  float rgb[3];
};

// A standard normal per pixel of the photo at (px, py), from a hash of the cell (Box-Muller
// on two uniform draws).
double speckle(double px, double py) {
  const auto cell = [](double v) {
    return static_cast<std::uint32_t>(static_cast<std::int64_t>(std::floor(v)) & 0xffffffff);
  };
  std::uint32_t hsh = cell(px) * 0x9E3779B1u ^ (cell(py) + 0x7F4A7C15u) * 0x85EBCA77u;
  auto next = [&] {
    hsh ^= hsh >> 16;
    hsh *= 0x7FEB352Du;
    hsh ^= hsh >> 15;
    hsh *= 0x846CA68Bu;
    hsh ^= hsh >> 16;
    return (hsh + 0.5) / 4294967296.0;
  };
  const double u1 = next(), u2 = next();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
}

struct Scene {
  const Image& env;
  const Image& background;
  const ChromeBallOptions& o;
  double L;       // ball distance, radii
  double median;  // the environment's median luminance
  Vec3 lamp;      // unit
  double lampCos;
  std::vector<Shape> shapes;
  double apparent;  // the ball's radius on the image plane (tan of the tangent cone's angle)

  // What a reflected ray from point p in direction r sees.
  void reflected(const Vec3& p, const Vec3& r, float* rgb) const {
    if (o.photographer) {
      // The camera (about the ball's size) and the photographer's body behind and below it.
      const float dark = static_cast<float>(0.02 * median),
                  skin = static_cast<float>(0.08 * median);
      if (hitSphere(p, r, Vec3(0, 0, 0), 0.8) > 0) {
        rgb[0] = rgb[1] = rgb[2] = dark;
        return;
      }
      if (hitSphere(p, r, Vec3(0, 1.2, -3.0), 1.6) > 0) {  // head
        rgb[0] = skin * 1.2f, rgb[1] = skin, rgb[2] = skin * 0.8f;
        return;
      }
      if (hitSphere(p, r, Vec3(0, -4.5, -3.5), 3.6) > 0) {  // body
        rgb[0] = rgb[1] = rgb[2] = dark * 1.5f;
        return;
      }
    }
    if (o.lampDegrees > 0 && glm::dot(r, lamp) >= lampCos) {
      rgb[0] = rgb[1] = rgb[2] = static_cast<float>(o.lampRadiance * median);
      return;
    }
    latLong(env, r, rgb);
  }

  // What a camera ray through image-plane point (X, Y) (up positive), direction d, sees past the
  // ball; (px, py): the ray's point in the photo's pixels.
  void missed(double X, double Y, const Vec3& d, double px, double py, float* rgb) const {
    latLong(background, d, rgb);
    if (o.texture > 0) {
      const float m = static_cast<float>(std::exp(o.texture * speckle(px, py)));
      for (int c = 0; c < 3; ++c) rgb[c] *= m;
    }
    const double u = X / apparent, v = Y / apparent;
    for (auto it = shapes.rbegin(); it != shapes.rend(); ++it) {
      const Shape& s = *it;
      const double dx = u - s.x, dy = v - s.y;
      bool inside = false;
      if (s.kind == 1) {
        inside = dx * dx + dy * dy <= s.a * s.a;
      } else {
        inside = std::abs(s.cosAngle * dx + s.sinAngle * dy) <= s.a &&
                 std::abs(-s.sinAngle * dx + s.cosAngle * dy) <= s.b;
      }
      if (inside) {
        std::copy_n(s.rgb, 3, rgb);
        return;
      }
    }
  }
};

void checkBall(const Image& environment, const ChromeBallOptions& o) {
  if (environment.empty() || environment.width != 2 * environment.height)
    throw Error("a chrome ball is simulated in a lat-long environment (2:1), not " +
                std::to_string(environment.width) + "x" + std::to_string(environment.height));
  if (o.background && (o.background->empty() || o.background->width != 2 * o.background->height))
    throw Error("the chrome ball's background must be a lat-long image (2:1)");
  if (!(o.distance > 0.5 && o.distance <= 1000))
    throw Error("the camera is 0.5 to 1000 ball diameters from the ball's centre, not " +
                std::to_string(o.distance));
  if (!(o.focalPixels > 0 && o.focalPixels < 1e6))
    throw Error("the focal length must be positive (pixels)");
  if (!(o.reflectance > 0 && o.reflectance <= 1))
    throw Error("the ball's reflectance is above 0 and at most 1");
  if (o.width < 8 || o.height < 8 || o.width > 16384 || o.height > 16384)
    throw Error("the photo is 8 to 16384 pixels on each side");
  if (o.supersample < 1 || o.supersample > 16)
    throw Error("supersampling is 1 to 16 rays per axis");
  if (!(o.jitter >= 0 && o.jitter <= 100)) throw Error("the jitter is 0 to 100 pixels");
  if (!(o.lampDegrees >= 0 && o.lampDegrees < 90))
    throw Error("the lamp's angular radius is 0 to 90 degrees");
  if (!(o.texture >= 0 && o.texture <= 4))
    throw Error("the background's texture is 0 to 4 (log units)");
  if (o.cropWidth || o.cropHeight) {
    if (o.cropWidth < 8 || o.cropHeight < 8 || o.cropX < 0 || o.cropY < 0 ||
        o.cropX + o.cropWidth > o.width || o.cropY + o.cropHeight > o.height)
      throw Error("the crop must lie inside the photo and be at least 8x8");
  }
}

}  // namespace

ChromeBallFrame renderChromeBall(const Image& environment, const ChromeBallOptions& o,
                                 double shiftX, double shiftY, int threads) {
  checkBall(environment, o);
  Scene scene{
      environment, o.background ? *o.background : environment, o, 2 * o.distance, 0, {}, 0, {}, 0};
  const LuminanceStats stats = luminanceStats(environment);
  scene.median = stats.median > 0 ? stats.median : std::max(stats.mean, 1e-6);
  scene.lamp = glm::normalize(o.lampDirection);
  scene.lampCos = std::cos(o.lampDegrees * kPi / 180);
  const double L = scene.L;
  scene.apparent = 1 / std::sqrt(L * L - 1);
  const double radius = o.focalPixels * scene.apparent;
  const double cx0 = (o.centerX >= 0 ? o.centerX : 0.5 * o.width) + shiftX;
  const double cy0 = (o.centerY >= 0 ? o.centerY : 0.5 * o.height) + shiftY;
  const bool cropped = o.cropWidth > 0;
  const int x0 = cropped ? o.cropX : 0, y0 = cropped ? o.cropY : 0;
  const int w = cropped ? o.cropWidth : o.width, h = cropped ? o.cropHeight : o.height;

  // Clutter over the whole photo's extent, the same in every frame (the seed is fixed: jitter
  // moves the camera, not the room).
  std::mt19937 rng(20240611u);
  const double extent = std::max(o.width, o.height) / o.focalPixels / scene.apparent;
  for (int i = 0; i < o.clutter; ++i) {
    Shape s{};
    s.kind = static_cast<int>(rng() % 3);
    s.x = (uniform01(rng) - 0.5) * extent;
    s.y = (uniform01(rng) - 0.5) * extent;
    s.a = 0.1 + 0.6 * uniform01(rng);
    s.b = s.kind == 2 ? 0.03 + 0.05 * uniform01(rng) : 0.1 + 0.6 * uniform01(rng);
    const double angle = uniform01(rng) * kPi;
    s.cosAngle = std::cos(angle);
    s.sinAngle = std::sin(angle);
    const double level = std::exp(std::log(0.05) + uniform01(rng) * std::log(60.0)) * scene.median;
    for (float& c : s.rgb) c = static_cast<float>(level * (0.6 + 0.8 * uniform01(rng)));
    scene.shapes.push_back(s);
  }

  ChromeBallFrame frame;
  frame.radiance = Image(w, h, 3);
  frame.circle = {cx0 - x0, cy0 - y0, radius};
  const int k = o.supersample;
  const double f = o.focalPixels;
  detail::parallelFor(h, threads, [&](int y) {
    for (int x = 0; x < w; ++x) {
      double sum[3] = {0, 0, 0};
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const double px = x0 + x + (i + 0.5) / k, py = y0 + y + (j + 0.5) / k;
          const double X = (px - cx0) / f, Y = -(py - cy0) / f;
          const Vec3 d = glm::normalize(Vec3(X, Y, 1));
          float rgb[3];
          // Ray from the origin against the unit sphere at (0, 0, L).
          const double b = d.z * L, disc = b * b - (L * L - 1);
          if (disc >= 0) {
            const Vec3 p = (b - std::sqrt(disc)) * d;
            const Vec3 n = p - Vec3(0, 0, L);
            const Vec3 r = d - 2 * glm::dot(d, n) * n;
            scene.reflected(p, glm::normalize(r), rgb);
            for (float& c : rgb) c *= static_cast<float>(o.reflectance);
          } else {
            scene.missed(X, Y, d, px, py, rgb);
          }
          for (int c = 0; c < 3; ++c) sum[c] += rgb[c];
        }
      float* out = frame.radiance.pixel(x, y);
      for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(sum[c] / (k * k));
    }
  });
  return frame;
}

ChromeBallBracket simulateChromeBall(const Image& environment, const CameraCurve& camera,
                                     const SimulateOptions& options, const ChromeBallOptions& ball,
                                     int threads) {
  checkBall(environment, ball);
  detail::checkSimulateOptions(environment, options);
  ChromeBallBracket result;
  SimulatedBracket& sim = result.simulated;
  std::mt19937 rng(options.seed * 2246822519u + 3266489917u);
  for (std::size_t j = 0; j < options.stops.size(); ++j) {
    const double sx = ball.jitter * (2 * uniform01(rng) - 1),
                 sy = ball.jitter * (2 * uniform01(rng) - 1);
    ChromeBallFrame frame = renderChromeBall(environment, ball, sx, sy, threads);
    if (ball.handCrop > 0) {
      // Cropped round the ball by hand: a margin of 0 .. handCrop pixels on each side, within
      // the photo.
      const Circle& c = frame.circle;
      auto margin = [&] {
        return static_cast<int>(std::floor(uniform01(rng) * (ball.handCrop + 1)));
      };
      const int x0 = std::max(0, static_cast<int>(std::floor(c.cx - c.radius)) - margin());
      const int y0 = std::max(0, static_cast<int>(std::floor(c.cy - c.radius)) - margin());
      const int x1 =
          std::min(frame.radiance.width, static_cast<int>(std::ceil(c.cx + c.radius)) + margin());
      const int y1 =
          std::min(frame.radiance.height, static_cast<int>(std::ceil(c.cy + c.radius)) + margin());
      Image crop(x1 - x0, y1 - y0, frame.radiance.channels);
      for (int y = y0; y < y1; ++y)
        std::copy_n(frame.radiance.pixel(x0, y), static_cast<std::size_t>(x1 - x0) * crop.channels,
                    crop.pixel(0, y - y0));
      frame.radiance = std::move(crop);
      frame.circle.cx -= x0;
      frame.circle.cy -= y0;
    }
    // One exposure scale for the whole bracket, from the first frame.
    if (j == 0) sim.scale = detail::simulationScale(frame.radiance, options);
    detail::addFrame(sim, detail::photograph(frame.radiance, camera, options, j, sim.scale),
                     options, j);
    result.circles.push_back(frame.circle);
  }
  sim.bracket.exposureSource = "times";
  sim.truth.assign(sim.bracket.size(), Homography{});
  validateBracket(sim.bracket, ball.handCrop > 0 ? FrameSizes::Any : FrameSizes::Same);
  return result;
}

void writeBallTruth(const std::filesystem::path& folder, const ChromeBallBracket& simulated) {
  const Bracket& bracket = simulated.simulated.bracket;
  std::ostringstream text;
  text << "# true circles of a simulated chrome ball (probe simulate --chrome-ball): per image, "
          "file, "
          "then the ball's outline cx cy r in pixels (pixel (x, y) covers [x, x+1) x [y, y+1))\n";
  for (std::size_t j = 0; j < bracket.size(); ++j) {
    const Circle& c = simulated.circles[j];
    char line[160];
    std::snprintf(line, sizeof line, "%s %.6f %.6f %.6f\n",
                  bracket.files[j].filename().string().c_str(), c.cx, c.cy, c.radius);
    text << line;
  }
  writeTextFile(folder / "ball.txt", text.str());
}

}  // namespace probe
