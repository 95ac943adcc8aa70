// The scene's `render` block, read into typed settings:
//
//   render:
//     enabled: true
//     fps: 30                      # frames per second of simulated time (own clock)
//     width: 640
//     height: 480
//     camera: {mode: fixed, position: [4, -4, 3], target: [0, 0, 0], fov: 45}   # without position and
//     #  target: framing the model's bounding box in the first frame, seen from (4, -4, 3)
//     #  mode: follow, link: chassis, offset: [-6, -3, 2.5]   eye = link origin + offset (world axes),
//     #                                                       looking at the link origin
//     #  mode: orbit, target: [0, 0, 0], radius: 5, height: 2, period: 10   (s per revolution)
//     overlay: {time: true, channel: crank_pivot.qd}   # a joints.csv column, drawn in a corner
//     shadows: true
//     ground: true                 # checker ground plane at z = ground_height
//     ground_height: 0.0
//     samples: 4                   # MSAA
//     compression: 1               # zlib level of the PNG frames
//     up: [0, 0, 1]                # world up for the camera
//
// Unknown keys and malformed values are InputErrors at the render block's line.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "model/scene.hpp"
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

FrameSettings frame_settings(const RenderSettings& render, const std::string& scene_file);

// `base` moved to look at the centre of the box [lo, hi] from the default direction (4, -4, 3),
// as far back as makes the box's bounding sphere fit the vertical and horizontal fields of view
// (aspect = width / height) with a 10 % margin.
Camera frame_box(const Camera& base, const Vec3& lo, const Vec3& hi, double aspect);

// The camera at simulated time t, given the followed link's world position (follow mode).
Camera camera_at(const FrameSettings& s, double t, const Vec3& followed = Vec3::Zero());

// One frame of the model at link poses X_WL (Model::links order) and simulated time t, drawn by
// `renderer` with the settings' camera: a fixed camera not placed by the scene frames the model's
// bounding box the first time and keeps that (s.camera_placed is set); the time overlay and, when
// `channel` is finite, the overlay channel's value. Throws InputError for a follow link the model
// lacks.
Image draw_frame(Renderer& renderer, const Model& model, FrameSettings& s, const std::vector<Transform>& X_WL, double t,
                 double channel = std::numeric_limits<double>::quiet_NaN());

}  // namespace loopsim::render
