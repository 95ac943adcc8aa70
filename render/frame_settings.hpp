// The scene's `render` block, read into typed settings:
//
//   render:
//     enabled: true
//     fps: 30                      # frames per second of simulated time (own clock)
//     width: 640
//     height: 480
//     camera: {mode: fixed, position: [4, -4, 3], target: [0, 0, 0], fov: 45}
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

#include <string>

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
  std::string follow_link;
  Vec3 offset{-4.0, -4.0, 2.5};  // follow
  double orbit_radius = 5.0, orbit_height = 2.0, orbit_period = 10.0;
  bool overlay_time = true;
  std::string overlay_channel;   // "<joint>.q" or "<joint>.qd"
  int compression = 1;
};

FrameSettings frame_settings(const RenderSettings& render, const std::string& scene_file);

// The camera at simulated time t, given the followed link's world position (follow mode).
Camera camera_at(const FrameSettings& s, double t, const Vec3& followed = Vec3::Zero());

}  // namespace loopsim::render
