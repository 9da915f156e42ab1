// Each layout's map between continuous pixel positions and directions, and its solid angle per
// unit pixel area: written once, templated on the scalar, in the convention directions.h states.
// directions.cpp instantiates them in double (the public API that tests and tools measure
// against); the resampler (samplers.h) in float, where the arc tangent is the polynomial below
// (2e-6 rad) instead of std::atan2. simd_latlong.h is latLongPosition<float> and the bilinear tap
// eight lanes at a time; convert_test checks it against the scalar path texel by texel.
//
// Disc layouts work in disc coordinates (a, b): the position from the centre in radii, a to the
// right, b up. Cube faces work in a face frame's (a, b) in [-1, 1]^2 (face_frames.h).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <numbers>

namespace probe::detail {

#define PROBE_HOT inline __attribute__((always_inline))

template <class T>
using Dir = glm::vec<3, T, glm::defaultp>;

template <class T>
constexpr T kPiOf = std::numbers::pi_v<T>;

// atan2 to within 2e-6 rad (a minimax polynomial on [0, 1] with octant folding): 1/700 of a
// texel of a 4096-wide lat-long, at a fifth of std::atan2's cost.
PROBE_HOT float fastAtan2(float y, float x) {
  constexpr float kPi = kPiOf<float>;
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  const float a = mx > 0 ? mn / mx : 0.0f;
  const float s = a * a;
  float r = (((((-0.01172120f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s -
              0.33262347f) *
                 s +
             0.99997726f) *
            a;
  if (ay > ax) r = 0.5f * kPi - r;
  if (x < 0) r = kPi - r;
  return std::copysign(r, y);
}

// The arc tangent each precision uses.
PROBE_HOT double layoutAtan2(double y, double x) { return std::atan2(y, x); }
PROBE_HOT float layoutAtan2(float y, float x) { return fastAtan2(y, x); }

// ---------------------------------------------------------------------------------- lat-long

template <class T>
PROBE_HOT Dir<T> latLongDirection(T x, T y, int width, int height) {
  const T phi = 2 * kPiOf<T> * (x / static_cast<T>(width) - T(0.5));
  const T theta = kPiOf<T> * (T(0.5) - y / static_cast<T>(height));
  const T ct = std::cos(theta);
  return {std::sin(phi) * ct, std::sin(theta), -std::cos(phi) * ct};
}

// The continuous position of a direction (any length, not zero); x in [-w/2, 3w/2) wraps.
template <class T>
PROBE_HOT void latLongPosition(Dir<T> d, int width, int height, T& x, T& y) {
  const T lon = layoutAtan2(d.x, -d.z);
  const T lat = layoutAtan2(d.y, std::sqrt(d.x * d.x + d.z * d.z));
  x = (lon * (T(0.5) / kPiOf<T>)+T(0.5)) * static_cast<T>(width);
  y = (T(0.5) - lat * (1 / kPiOf<T>)) * static_cast<T>(height);
}

template <class T>
PROBE_HOT T latLongSolidAngle(T y, int width, int height) {
  const T w = static_cast<T>(width), h = static_cast<T>(height);
  return (2 * kPiOf<T> / w) * (kPiOf<T> / h) * std::cos(kPiOf<T> * (T(0.5) - y / h));
}

// ------------------------------------------------------------- angular map and mirror ball

// The direction seen at position (a, b) of a disc whose radius r maps to the angle theta(r) from
// forward (-Z), or false outside the disc: what every disc layout shares.
template <class T, class Theta>
PROBE_HOT bool radialDirection(T a, T b, Theta&& theta, Dir<T>& d) {
  const T r = std::sqrt(a * a + b * b);
  if (!(r <= 1)) return false;
  if (r <= 0) {
    d = {0, 0, -1};
    return true;
  }
  const T t = theta(r);
  const T s = std::sin(t) / r;
  d = {s * a, s * b, -std::cos(t)};
  return true;
}

// The direction seen at disc position (a, b), or false outside the disc.
template <class T>
PROBE_HOT bool discDirection(T a, T b, bool ball, Dir<T>& d) {
  return radialDirection(
      a, b, [ball](T r) { return ball ? 2 * std::asin(std::min(r, T(1))) : kPiOf<T> * r; }, d);
}

// The disc position of a direction (any length, not zero): its distance from the centre in radii
// (0 forward, 1 straight back) and (a, b).
template <class T>
PROBE_HOT T discRadius(Dir<T> d, bool ball) {
  const T t = std::sqrt(d.x * d.x + d.y * d.y);
  if (ball) {  // sin(angle / 2), without trigonometry
    const T len = std::sqrt(t * t + d.z * d.z);
    return len > 0 ? std::sqrt(std::max(T(0), T(0.5) * (1 + d.z / len))) : T(0);
  }
  return layoutAtan2(t, -d.z) * (1 / kPiOf<T>);
}

template <class T>
PROBE_HOT void discPosition(Dir<T> d, T r, T& a, T& b) {
  const T t = std::sqrt(d.x * d.x + d.y * d.y);
  if (t <= T(1e-12)) {  // on the axis: the centre, or (straight back) any point of the rim
    a = d.z > 0 ? r : T(0);
    b = 0;
    return;
  }
  a = r * d.x / t;
  b = r * d.y / t;
}

// Steradians per unit of disc area (in radii squared), 0 outside.
template <class T>
PROBE_HOT T discSolidAngle(T a, T b, bool ball) {
  const T r = std::sqrt(a * a + b * b);
  if (!(r <= 1)) return 0;
  if (ball) return 4;
  return r > T(1e-6) ? kPiOf<T> * std::sin(kPiOf<T> * r) / r : kPiOf<T> * kPiOf<T>;
}

// A mirror ball photographed from L ball radii (L > 1) by a pinhole camera on its axis
// (the simulator's renderChromeBall): the ball's outline is the tangent cone's circle, so disc
// radius rho (in outline radii) is the camera ray at angle alpha from the axis with
// tan alpha = rho / sqrt(L^2 - 1). The ray meets the sphere where, by the law of sines in the
// triangle camera / centre / hit, the normal lies beta = asin(L sin alpha) - alpha from the axis,
// and the mirror turns it to theta = 2 beta + alpha from forward; the incidence angle is
// beta + alpha. As L grows, theta -> 2 asin(rho), the orthographic ball. The rim (rho = 1)
// shows pi - asin(1 / L): directions closer to straight back are hidden behind the ball.
template <class T>
struct BallAngles {
  T theta, incidence;
};

template <class T>
PROBE_HOT BallAngles<T> perspectiveBallAngles(T rho, T L) {
  const T apparent = 1 / std::sqrt(L * L - 1);
  const T t = rho * apparent;  // tan alpha
  const T sinAlpha = t / std::sqrt(1 + t * t);
  const T alpha = std::atan(t);
  const T hit = std::asin(std::min(T(1), L * sinAlpha));  // pi - the angle at the hit point
  return {2 * hit - alpha, hit};
}

// The disc radius (0..1) of reflection angle theta from forward, and the incidence angle there:
// theta(beta) = 2 beta + atan2(sin beta, L - cos beta) is increasing on [0, acos(1 / L)], solved
// by safeguarded Newton steps (to 1e-13 rad in double); beyond the rim's angle, the rim.
template <class T>
PROBE_HOT T perspectiveBallRadius(T theta, T L, T* incidence = nullptr) {
  const T betaMax = std::acos(1 / L);
  T lo = 0, hi = betaMax, beta = std::clamp(theta / 2, lo, hi);
  for (int i = 0; i < 60; ++i) {
    const T den = L - std::cos(beta);
    const T f = 2 * beta + std::atan2(std::sin(beta), den) - theta;
    if (f > 0)
      hi = beta;
    else
      lo = beta;
    const T dAlpha = (L * std::cos(beta) - 1) / (den * den + std::sin(beta) * std::sin(beta));
    T next = beta - f / (2 + dAlpha);
    if (!(next > lo && next < hi)) next = T(0.5) * (lo + hi);
    if (std::fabs(next - beta) < T(1e-14)) {
      beta = next;
      break;
    }
    beta = next;
  }
  const T s = std::sin(beta), den = L - std::cos(beta);
  if (incidence) *incidence = beta + std::atan2(s, den);
  return std::min(T(1), std::sqrt(L * L - 1) * s / den);
}

// Steradians per unit of disc area (in radii squared) of the perspective ball at disc radius rho,
// sin(theta) / rho * dtheta / drho; 0 outside. It grows without bound towards the rim.
template <class T>
PROBE_HOT T perspectiveBallSolidAngle(T a, T b, T L) {
  const T rho = std::sqrt(a * a + b * b);
  if (!(rho <= 1)) return 0;
  const T apparent = 1 / std::sqrt(L * L - 1);
  const T t = rho * apparent;
  const T sinAlpha = t / std::sqrt(1 + t * t), cosAlpha = 1 / std::sqrt(1 + t * t);
  const T q = std::max(T(1e-12), 1 - L * L * sinAlpha * sinAlpha);
  const T dThetaDAlpha = 2 * L * cosAlpha / std::sqrt(q) - 1;
  const T dThetaDRho = dThetaDAlpha * apparent / (1 + t * t);
  if (rho < T(1e-6)) return dThetaDRho * dThetaDRho;
  return std::sin(perspectiveBallAngles(rho, L).theta) / rho * dThetaDRho;
}

// The direction seen at disc position (a, b) of the perspective ball, or false outside the disc.
template <class T>
PROBE_HOT bool perspectiveBallDirection(T a, T b, T L, Dir<T>& d) {
  return radialDirection(
      a, b, [L](T r) { return perspectiveBallAngles(r, L).theta; }, d);
}

// The ball's reflectance at an incidence angle: Schlick's approximation with F0 the reflectance
// at normal incidence, rising to 1 at grazing incidence (the rim).
template <class T>
PROBE_HOT T schlickReflectance(T f0, T incidence) {
  const T m = std::max(T(0), 1 - std::cos(incidence));
  const T m2 = m * m;
  return f0 + (1 - f0) * m2 * m2 * m;
}

// ----------------------------------------------------------------------------- cube faces

// A face's frame maps its position (a, b) in [-1, 1]^2 (a to the right, b down the face) to the
// direction n + a r + b d.
template <class T>
struct FaceFrameOf {
  Dir<T> n, r, d;
};

template <class T>
PROBE_HOT Dir<T> faceDirection(const FaceFrameOf<T>& f, T a, T b) {
  return f.n + a * f.r + b * f.d;
}

// (a, b) of a direction on a face's plane (extended past its edges).
template <class T>
PROBE_HOT void onFace(const FaceFrameOf<T>& f, Dir<T> d, T& a, T& b) {
  const T major = glm::dot(d, f.n);
  const T inv = major > T(1e-6) ? 1 / major : T(1e6);
  a = glm::dot(d, f.r) * inv;
  b = glm::dot(d, f.d) * inv;
}

// The OpenGL face (CubeFace order) holding a direction and its (a, b) in that face's frame
// (face_frames.h glFrames), as the cube map specification's (sc, tc, ma) table selects it.
template <class T>
PROBE_HOT int glFace(Dir<T> d, T& a, T& b) {
  const T ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
  if (ax >= ay && ax >= az) {
    const T inv = 1 / ax;
    b = -d.y * inv;
    if (d.x >= 0) {
      a = -d.z * inv;
      return 0;
    }
    a = d.z * inv;
    return 1;
  }
  if (ay >= az) {
    const T inv = 1 / ay;
    a = d.x * inv;
    if (d.y >= 0) {
      b = d.z * inv;
      return 2;
    }
    b = -d.z * inv;
    return 3;
  }
  const T inv = 1 / az;
  b = -d.y * inv;
  if (d.z >= 0) {
    a = d.x * inv;
    return 4;
  }
  a = -d.x * inv;
  return 5;
}

// Steradians per unit area of a face whose side spans `span` texels, at frame position (a, b).
template <class T>
PROBE_HOT T faceSolidAngle(T a, T b, T span) {
  const T q = 1 + a * a + b * b;
  return (4 / (span * span)) / (q * std::sqrt(q));
}

}  // namespace probe::detail
