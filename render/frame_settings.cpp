#include "render/frame_settings.hpp"

#include "render/draw_list.hpp"
#include "render/overlay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

namespace loopsim::render {

namespace {

struct Reader {
  const RenderSettings& r;
  SourceLocation where;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(where, "render." + key + " " + what);
  }

  double number(const std::string& key, const std::string& text) const {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) fail(key, "must be a number, not '" + text + "'");
    return v;
  }

  Vec3 vec3(const std::string& key, std::string text) const {
    for (char& c : text)
      if (c == '[' || c == ']' || c == ',') c = ' ';
    std::istringstream in(text);
    Vec3 v;
    std::string a, b, c, extra;
    if (!(in >> a >> b >> c) || (in >> extra)) fail(key, "must be a list of 3 numbers");
    v << number(key, a), number(key, b), number(key, c);
    return v;
  }

  bool boolean(const std::string& key, const std::string& text) const {
    if (text == "true") return true;
    if (text == "false") return false;
    fail(key, "must be true or false, not '" + text + "'");
  }
};

}  // namespace

FrameSettings frame_settings(const RenderSettings& render, const std::string& scene_file) {
  FrameSettings s;
  Reader rd{render, render.where.file.empty() ? SourceLocation{scene_file, 0} : render.where};
  static const std::set<std::string> known{"fps", "width", "height", "camera.mode", "camera.position", "camera.target",
                                           "camera.fov", "camera.link", "camera.offset", "camera.radius", "camera.height",
                                           "camera.period", "overlay.time", "overlay.channel", "shadows", "level_of_detail", "ground",
                                           "ground_height", "samples", "compression", "up"};
  for (const auto& [key, value] : render.values) {
    if (!known.count(key)) rd.fail(key, "is not a render setting (known: fps, width, height, camera.{mode, position, target, fov, link, offset, radius, height, period}, overlay.{time, channel}, shadows, level_of_detail, ground, ground_height, samples, compression, up)");
    if (key == "fps") s.fps = rd.number(key, value);
    else if (key == "width") s.options.width = static_cast<int>(rd.number(key, value));
    else if (key == "height") s.options.height = static_cast<int>(rd.number(key, value));
    else if (key == "camera.mode") {
      if (value == "fixed") s.mode = FrameSettings::CameraMode::Fixed;
      else if (value == "follow") s.mode = FrameSettings::CameraMode::Follow;
      else if (value == "orbit") s.mode = FrameSettings::CameraMode::Orbit;
      else rd.fail(key, "must be fixed, follow or orbit, not '" + value + "'");
    } else if (key == "camera.position") {
      s.camera.eye = rd.vec3(key, value);
      s.camera_placed = true;
    } else if (key == "camera.target") {
      s.camera.target = rd.vec3(key, value);
      s.camera_placed = true;
    }
    else if (key == "camera.fov") s.camera.fov_deg = rd.number(key, value);
    else if (key == "camera.link") s.follow_link = value;
    else if (key == "camera.offset") s.offset = rd.vec3(key, value);
    else if (key == "camera.radius") s.orbit_radius = rd.number(key, value);
    else if (key == "camera.height") s.orbit_height = rd.number(key, value);
    else if (key == "camera.period") s.orbit_period = rd.number(key, value);
    else if (key == "overlay.time") s.overlay_time = rd.boolean(key, value);
    else if (key == "overlay.channel") s.overlay_channel = value;
    else if (key == "shadows") s.options.shadows = rd.boolean(key, value);
    else if (key == "level_of_detail") s.options.level_of_detail = rd.boolean(key, value);
    else if (key == "ground") s.options.ground = rd.boolean(key, value);
    else if (key == "ground_height") s.options.ground_height = rd.number(key, value);
    else if (key == "samples") s.options.samples = static_cast<int>(rd.number(key, value));
    else if (key == "compression") s.compression = static_cast<int>(rd.number(key, value));
    else if (key == "up") s.camera.up = rd.vec3(key, value);
  }
  if (!(s.fps > 0)) rd.fail("fps", "must be positive");
  if (s.options.width < 16 || s.options.height < 16 || s.options.width > 8192 || s.options.height > 8192)
    rd.fail("width", "and render.height must be between 16 and 8192 pixels");
  if (!(s.camera.fov_deg > 1 && s.camera.fov_deg < 179)) rd.fail("camera.fov", "must be between 1 and 179 degrees");
  if (s.mode == FrameSettings::CameraMode::Follow && s.follow_link.empty()) rd.fail("camera.link", "is needed by camera.mode follow");
  if (s.mode == FrameSettings::CameraMode::Orbit && !(s.orbit_period > 0 && s.orbit_radius > 0))
    rd.fail("camera.period", "and render.camera.radius must be positive for camera.mode orbit");
  if (s.compression < 0 || s.compression > 9) rd.fail("compression", "must be a zlib level 0-9");
  if (s.options.samples < 1) s.options.samples = 1;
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

Image draw_frame(Renderer& renderer, const Model& model, FrameSettings& s, const std::vector<Transform>& X_WL, double t,
                 double channel) {
  Vec3 followed = Vec3::Zero();
  if (s.mode == FrameSettings::CameraMode::Follow) {
    const int l = model.find_link(s.follow_link);
    if (l < 0) throw InputError({model.file, 0}, "render.camera.link names unknown link '" + s.follow_link + "'");
    followed = X_WL[l].p;
  }
  const std::vector<DrawItem> items = build_scene(model, X_WL);
  if (s.mode == FrameSettings::CameraMode::Fixed && !s.camera_placed && !items.empty()) {
    // No camera given: frame the model as it is in the first frame, and keep that camera.
    const auto [lo, hi] = bounding_box(items);
    s.camera = frame_box(s.camera, lo, hi, static_cast<double>(s.options.width) / s.options.height);
    s.camera_placed = true;
  }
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
