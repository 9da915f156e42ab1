// A hand-held bracket: each frame photographed through its own camera pose. The image of a
// rotating camera moves by the homography K R K^-1 (K the intrinsics of a pinhole of the given
// field of view), which is what a hand holding a camera mostly does between frames; a step along
// the axis adds a scale. Each frame is resampled from the scene radiance (bicubic, in linear
// light) before the camera's curve, noise and quantisation, so it is a photograph of the moved
// scene rather than a warped LDR image.
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "probe/core/error.h"
#include "simulate_detail.h"

namespace probe::detail {
namespace {

constexpr double kRadians = 3.141592653589793 / 180.0;

// Uniform in [-1, 1) from mt19937's raw output (the standard's distributions differ between
// library implementations; this is the same everywhere).
double uniform(std::mt19937& rng) { return static_cast<double>(rng()) / 2147483648.0 - 1.0; }

Homography fromMatx(const cv::Matx33d& m) {
  Homography h;
  for (int i = 0; i < 9; ++i) h.m[i] = m.val[i] / m.val[8];
  return h;
}

}  // namespace

SimulatedBracket simulateShakenBracket(const Image& radiance, const CameraCurve& camera,
                                       const SimulateOptions& options) {
  const ShakeOptions& shake = options.shake;
  if (!(shake.fovDegrees >= 1 && shake.fovDegrees <= 170))
    throw Error("a shaken camera's field of view is 1 to 170 degrees, not " +
                std::to_string(shake.fovDegrees));
  if (!(shake.maxShift >= 0 && shake.maxShift <= 0.2 && shake.maxRollDegrees >= 0 &&
        shake.maxRollDegrees <= 20 && shake.maxScale >= 0 && shake.maxScale <= 0.1))
    throw Error("shake bounds: shift 0 .. 0.2 of the width, roll 0 .. 20 degrees, scale 0 .. 0.1");
  const int width = radiance.width, height = radiance.height;
  const double cx = (width - 1) / 2.0, cy = (height - 1) / 2.0;
  const double f = (width / 2.0) / std::tan(shake.fovDegrees * kRadians / 2);
  const cv::Matx33d k(f, 0, cx, 0, f, cy, 0, 0, 1);
  // Each frame's pose: frame pixel -> the pixel of the (unmagnified) scene it sees.
  std::mt19937 rng(options.seed * 2654435761u + 12345u);
  std::vector<cv::Matx33d> pose;
  for (std::size_t j = 0; j < options.stops.size(); ++j) {
    const double yaw = std::atan(uniform(rng) * shake.maxShift * width / f);
    const double pitch = std::atan(uniform(rng) * shake.maxShift * width / f);
    const double roll = uniform(rng) * shake.maxRollDegrees * kRadians;
    const double scale = 1 + uniform(rng) * shake.maxScale;
    const cv::Matx33d ry(std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0,
                         std::cos(yaw));
    const cv::Matx33d rx(1, 0, 0, 0, std::cos(pitch), -std::sin(pitch), 0, std::sin(pitch),
                         std::cos(pitch));
    const cv::Matx33d rz(std::cos(roll), -std::sin(roll), 0, std::sin(roll), std::cos(roll), 0, 0,
                         0, 1);
    const cv::Matx33d zoom(scale, 0, cx * (1 - scale), 0, scale, cy * (1 - scale), 0, 0, 1);
    pose.push_back(k * rz * ry * rx * k.inv() * zoom);
  }
  // The magnification about the centre that keeps every frame's corners (and so, for transforms
  // this close to the identity, the whole frame) two pixels inside the scene, for the bicubic
  // footprint.
  double magnify = 1;
  for (const cv::Matx33d& p : pose)
    for (double x : {0.0, width - 1.0})
      for (double y : {0.0, height - 1.0}) {
        const cv::Vec3d q = p * cv::Vec3d(x, y, 1);
        magnify = std::max({magnify, std::abs(q[0] / q[2] - cx) / (cx - 2),
                            std::abs(q[1] / q[2] - cy) / (cy - 2)});
      }
  const cv::Matx33d shrink(1 / magnify, 0, cx * (1 - 1 / magnify), 0, 1 / magnify,
                           cy * (1 - 1 / magnify), 0, 0, 1);

  SimulatedBracket result;
  result.scale = simulationScale(radiance, options);
  Bracket& bracket = result.bracket;
  const int channels = std::min(radiance.channels, 3);
  cv::Mat scene(height, width, CV_32FC(channels));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) {
        const float e =
            radiance.pixels[(static_cast<std::size_t>(y) * width + x) * radiance.channels + c];
        scene.ptr<float>(y)[x * channels + c] = std::isfinite(e) && e > 0 ? e : 0.0f;
      }
  for (std::size_t j = 0; j < options.stops.size(); ++j) {
    cv::Mat frame;
    cv::warpPerspective(scene, frame, shrink * pose[j], scene.size(),
                        cv::INTER_CUBIC | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    Image shaken(width, height, channels);
    for (int y = 0; y < height; ++y)
      std::copy_n(frame.ptr<float>(y), static_cast<std::size_t>(width) * channels,
                  shaken.pixel(0, y));
    addFrame(result, photograph(shaken, camera, options, j, result.scale), options, j);
  }
  bracket.exposureSource = "times";
  validateBracket(bracket);
  // The reference's pixel x shows scene point shrink * pose_r * x, which frame j shows at
  // (shrink * pose_j)^-1 of it: the magnification cancels.
  const std::vector<std::size_t> order = bracket.byExposure();
  const cv::Matx33d reference = pose[order[order.size() / 2]];
  for (std::size_t j = 0; j < bracket.size(); ++j)
    result.truth.push_back(fromMatx(pose[j].inv() * reference));
  return result;
}

}  // namespace probe::detail
