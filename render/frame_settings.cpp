#include "render/frame_settings.hpp"

#include "render/draw_list.hpp"
#include "render/overlay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace loopsim::render {

FrameSettings frame_settings(const RenderSettings& r) {
  FrameSettings s;
  s.fps = r.fps;
  s.options.width = r.width;
  s.options.height = r.height;
  s.options.shadows = r.shadows;
  s.options.level_of_detail = r.level_of_detail;
  s.options.ground = r.ground;
  s.options.ground_height = r.ground_height;
  s.options.samples = r.samples;
  switch (r.camera_mode) {
    case RenderSettings::CameraMode::Fixed: s.mode = FrameSettings::CameraMode::Fixed; break;
    case RenderSettings::CameraMode::Follow: s.mode = FrameSettings::CameraMode::Follow; break;
    case RenderSettings::CameraMode::Orbit: s.mode = FrameSettings::CameraMode::Orbit; break;
  }
  if (r.camera_position) s.camera.eye = *r.camera_position;
  if (r.camera_target) s.camera.target = *r.camera_target;
  s.camera_placed = r.camera_position || r.camera_target;
  s.camera.fov_deg = r.fov_deg;
  s.camera.up = r.up;
  s.follow_link = r.follow_link;
  s.offset = r.follow_offset;
  s.orbit_radius = r.orbit_radius;
  s.orbit_height = r.orbit_height;
  s.orbit_period = r.orbit_period;
  s.overlay_time = r.overlay_time;
  s.overlay_channel = r.overlay_channel;
  s.compression = r.compression;
  return s;
}

Camera frame_box(const Camera& base, const Vec3& lo, const Vec3& hi, double aspect) {
  Camera c = base;
  const Vec3 centre = 0.5 * (lo + hi);
  const double r = std::max(0.5 * (hi - lo).norm(), 1e-3);  // the box's bounding sphere
  const double half_v = 0.5 * base.fov_deg * M_PI / 180.0;
  const double half_h = std::atan(std::max(aspect, 1e-3) * std::tan(half_v));
  // The sphere touches the narrower half-angle's sides at distance r / sin(half); 10 % margin.
  const double d = 1.1 * r / std::sin(std::min(half_v, half_h));
  c.target = centre;
  c.eye = centre + d * Vec3(4.0, -4.0, 3.0).normalized();  // the default direction of view
  c.near_m = std::min(base.near_m, 0.5 * (d - r));
  c.far_m = std::max(base.far_m, d + 4.0 * r);
  return c;
}

Camera camera_at(const FrameSettings& s, double t, const Vec3& followed) {
  Camera c = s.camera;
  switch (s.mode) {
    case FrameSettings::CameraMode::Fixed:
      break;
    case FrameSettings::CameraMode::Follow:
      c.target = followed;
      c.eye = followed + s.offset;
      break;
    case FrameSettings::CameraMode::Orbit: {
      const double a = 2.0 * M_PI * t / s.orbit_period;
      c.eye = s.camera.target + Vec3(s.orbit_radius * std::cos(a), s.orbit_radius * std::sin(a), s.orbit_height);
      break;
    }
  }
  return c;
}

void place_camera(FrameSettings& s, const std::vector<DrawItem>& items) {
  if (s.mode != FrameSettings::CameraMode::Fixed || s.camera_placed || items.empty()) return;
  const auto [lo, hi] = bounding_box(items);
  s.camera = frame_box(s.camera, lo, hi, static_cast<double>(s.options.width) / s.options.height);
  s.camera_placed = true;
}

Image draw_frame(Renderer& renderer, const Model& model, FrameSettings& s, const std::vector<Transform>& X_WL, double t,
                 double channel) {
  Vec3 followed = Vec3::Zero();
  if (s.mode == FrameSettings::CameraMode::Follow) {
    const int l = model.find_link(s.follow_link);
    if (l < 0) throw InputError({model.file, 0}, "render.camera.link names unknown link '" + s.follow_link + "'");
    followed = X_WL[l].p;
  }
  const std::vector<DrawItem> items = build_scene(model, X_WL);
  place_camera(s, items);
  renderer.draw(items, camera_at(s, t, followed));
  Image image = renderer.read();
  char text[96];
  const int scale = std::max(1, s.options.height / 240);
  if (s.overlay_time) {
    std::snprintf(text, sizeof text, "t = %.3f s", t);
    draw_text(image, 8 * scale, 8 * scale, text, {20, 20, 20, 255}, scale);
  }
  if (std::isfinite(channel)) {
    std::snprintf(text, sizeof text, "%s = %.4g", s.overlay_channel.c_str(), channel);
    draw_text(image, 8 * scale, 20 * scale, text, {20, 20, 20, 255}, scale);
  }
  return image;
}

}  // namespace loopsim::render
