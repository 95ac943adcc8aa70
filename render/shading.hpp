// The renderer's lighting model, in one place: the constants the shaders receive and a CPU
// reference of the fragment shader's Blinn–Phong formula (the tests predict pixel values with it).
//
//   colour = base · (ambient + diffuse · max(n·l, 0) · vis) + specular · (n·h)^shininess · vis
//   h = normalize(l + v); l: unit vector towards the light; v: towards the eye; vis: 1 lit, 0 in
//   shadow (PCF gives values between). The specular term is white and zero where n·l <= 0.
//   Channels are clamped to [0, 1] and stored as round(255 · c); no gamma curve is applied.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "common/math.hpp"

namespace loopsim::render::shading {

inline constexpr float kAmbient = 0.30f;
inline constexpr float kDiffuse = 0.70f;
inline constexpr float kSpecular = 0.20f;  // bodies; the ground has no specular term
inline constexpr float kShininess = 48.0f;

// The ground: a checker of 1 m tiles in two greys, box-filtered over each pixel's footprint (it
// turns to their mean towards the horizon instead of aliasing), lit without the specular term
// (specular = 0 below), fading into the background colour between kFogStart and kFogEnd of the
// camera's far distance (hides the plane's edge).
inline constexpr std::array<float, 3> kCheckerLight{0.80f, 0.80f, 0.78f};
inline constexpr std::array<float, 3> kCheckerDark{0.60f, 0.61f, 0.62f};
inline constexpr double kTile = 1.0;  // m
inline constexpr double kFogStart = 0.4, kFogEnd = 0.9;

// The shader's formula for one channel set (linear colour in [0, 1] before 8-bit rounding).
inline std::array<double, 3> blinn_phong(const std::array<double, 3>& base, const Vec3& n, const Vec3& to_light,
                                         const Vec3& to_eye, double visibility = 1.0,
                                         double specular = kSpecular) {
  const Vec3 nn = n.normalized(), l = to_light.normalized();
  const double ndl = std::max(nn.dot(l), 0.0);
  const Vec3 h = (l + to_eye.normalized()).normalized();
  const double spec = ndl > 0.0 ? std::pow(std::max(nn.dot(h), 0.0), double(kShininess)) : 0.0;
  std::array<double, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[k] = std::clamp(base[k] * (kAmbient + kDiffuse * ndl * visibility) + specular * spec * visibility, 0.0, 1.0);
  return c;
}

// round(255 · c), as the GL conversion to RGBA8 does.
inline int to_byte(double c) { return static_cast<int>(std::lround(255.0 * std::clamp(c, 0.0, 1.0))); }

}  // namespace loopsim::render::shading
