// The renderer's side of the scene's `render` block (model/scene.hpp, RenderSettings, read and
// checked with the scene): the options and camera it gives the renderer, and the camera's motion.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/scene.hpp"
#include "render/draw_list.hpp"
#include "render/renderer.hpp"

namespace loopsim::render {

struct FrameSettings {
  double fps = 30.0;
  RenderOptions options;
  enum class CameraMode { Fixed, Follow, Orbit };
  CameraMode mode = CameraMode::Fixed;
  Camera camera;                 // fixed: eye/target; others: fov, up, near/far
  bool camera_placed = false;    // camera.position or camera.target given; else a fixed camera
                                 // frames the model's bounding box in the first frame
  std::string follow_link;
  Vec3 offset{-4.0, -4.0, 2.5};  // follow
  double orbit_radius = 5.0, orbit_height = 2.0, orbit_period = 10.0;
  bool overlay_time = true;
  std::string overlay_channel;   // "<joint>.q" or "<joint>.qd"
  int compression = 1;
};

// The frame settings of a scene's render block (checked when the scene was read: no errors here).
FrameSettings frame_settings(const RenderSettings& render);

// `base` moved to look at the centre of the box [lo, hi] from the default direction (4, -4, 3),
// as far back as makes the box's bounding sphere fit the vertical and horizontal fields of view
// (aspect = width / height) with a 10 % margin.
Camera frame_box(const Camera& base, const Vec3& lo, const Vec3& hi, double aspect);

// The camera at simulated time t, given the followed link's world position (follow mode).
Camera camera_at(const FrameSettings& s, double t, const Vec3& followed = Vec3::Zero());

// A fixed camera not placed by the scene frames the bounding box of `items` (the first frame's)
// and keeps that: s.camera_placed is set. Nothing to frame, or a camera already placed, leaves s
// as it is.
void place_camera(FrameSettings& s, const std::vector<DrawItem>& items);

// One frame of the model at link poses X_WL (Model::links order) and simulated time t, drawn by
// `renderer` with the settings' camera (place_camera first); the time overlay and, when `channel`
// is finite, the overlay channel's value. Throws InputError for a follow link the model lacks.
Image draw_frame(Renderer& renderer, const Model& model, FrameSettings& s, const std::vector<Transform>& X_WL, double t,
                 double channel = std::numeric_limits<double>::quiet_NaN());

}  // namespace loopsim::render
