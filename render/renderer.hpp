// Off-screen rendering with OSMesa: an RAII context and a renderer that draws a DrawItem list
// with a perspective camera, a directional light + ambient (per-pixel lighting), a ground plane
// with a checker, shadows and anti-aliasing where they stay cheap, into an RGBA8 image whose first
// row is the TOP of the picture (GL's origin is bottom-left; the renderer flips on readback).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "render/draw_list.hpp"
#include "render/image.hpp"

namespace loopsim::render {

struct Camera {
  Vec3 eye{4.0, -4.0, 3.0};
  Vec3 target = Vec3::Zero();
  Vec3 up = Vec3::UnitZ();
  double fov_deg = 45.0;                 // vertical field of view
  double near_m = 0.05, far_m = 200.0;
};

struct RenderOptions {
  int width = 640, height = 480;
  bool ground = true;                    // checker ground plane
  double ground_height = 0.0;            // m, plane z = ground_height (world z up) ...
  Vec3 ground_normal = Vec3::UnitZ();    // ... or the plane normal to this through the origin
  bool shadows = true;
  // The shadow map's largest side in texels; a frame uses fewer where one texel per pixel footprint
  // at the nearest caster needs fewer (render/renderer.cpp, the shadow pass).
  int shadow_map_size = 1024;
  int samples = 1;                       // MSAA samples (llvmpipe offers 4; costs ~45 % of the frame rate)
  // Level of detail for meshes of 256 triangles or more: a chain of simplified versions (the first
  // ≤ 0.5 % of the mesh's extent and at most an eighth of its triangles, each next a quarter of the
  // one before, down to fewer than 256), and each draw takes the coarsest whose deviation bound is
  // invisible: below half a pixel at the item's nearest point in the picture, below one texel in
  // the shadow map.
  bool level_of_detail = true;
  // Items whose bounding sphere lies wholly outside the view frustum are not drawn in the main pass,
  // and casters whose shadow cannot reach it (the sphere swept along the light stays outside) not
  // in the shadow pass, whose map then covers only the casters that matter. The picture is the
  // same; llvmpipe would transform every vertex of such an item only to clip its triangles away.
  bool frustum_culling = true;
  std::array<float, 3> background{0.85f, 0.88f, 0.92f};
  Vec3 light_direction{-0.4, -0.3, -1.0};  // world, towards which the light shines
  // The copy of libOSMesa the renderer's context is made in (gl_context.hpp, instances): renderers
  // drawing in parallel threads each take their own.
  int gl_instance = 0;
};

// Throws RenderError (with a clear message) when OSMesa is missing or the context fails.
class Renderer {
 public:
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  void draw(const std::vector<DrawItem>& items, const Camera& camera);
  // The last drawn frame, read back and flipped to top-first rows.
  const Image& read();

  // What the last draw() sent to the GL: triangles in the main pass (ground included) and in the
  // shadow pass, after the level-of-detail choice.
  struct FrameStats {
    long triangles = 0, shadow_triangles = 0;
    int culled = 0;  // items outside the view frustum, not drawn in the main pass
    int shadow_culled = 0;  // casters whose shadow cannot reach the view, not drawn in the shadow pass
  };
  FrameStats stats() const;
  // The copy of libOSMesa the context was made in: options.gl_instance, or 0 where that copy could
  // not be loaded (gl_context.hpp).
  int gl_instance() const;
  // Waits until the last draw() is rasterized (glFinish; read() waits by itself): for timing.
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace loopsim::render
