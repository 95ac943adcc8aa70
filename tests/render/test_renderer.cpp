// The OSMesa renderer, PNG files, meshes, image comparison and the text overlay.
//
// Pixel values are predicted from the lighting model (render/shading.hpp, the CPU copy of the
// fragment shader's formula) and camera geometry from the field of view and distance. Tolerances:
// ±1 level per channel where a value is predicted exactly (the shader runs in float and llvmpipe's
// pow/normalize are approximations, so the last 8-bit rounding can go either way); ±1 pixel at
// edges, where 4× MSAA gives partially covered pixels (a pixel counts as covered when more than half
// of it is, as its centre would be without MSAA).
#include <gtest/gtest.h>
#include <fstream>

#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <thread>
#include <cstring>

#include <unistd.h>

#include "render/gl_context.hpp"
#include "render/image_diff.hpp"
#include "render/mesh_cache.hpp"
#include "render/overlay.hpp"
#include "render/png_io.hpp"
#include "render/renderer.hpp"
#include "render/shading.hpp"
#include "test_util.hpp"

namespace loopsim::render {
namespace {

namespace fs = std::filesystem;

std::string render_data(const std::string& name) { return test::data("render/" + name); }

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("loopsim_test_render_" + std::to_string(::getpid()) + "_" + name);
}

struct Pixel {
  int r, g, b, a;
};

Pixel at(const Image& image, int x, int y) {
  const std::uint8_t* p = &image.rgba[(std::size_t(y) * image.width + x) * 4];
  return {p[0], p[1], p[2], p[3]};
}

int brightness(const Pixel& p) { return p.r + p.g + p.b; }

DrawItem item(DrawItem::Shape shape, const Vec3& position, const Vec3& scale, std::array<float, 4> rgba) {
  DrawItem d;
  d.shape = shape;
  d.X_WG.p = position;
  d.scale = scale;
  d.rgba = rgba;
  return d;
}

DrawItem mesh_item(const std::string& path, const Vec3& position, const Vec3& scale = Vec3::Ones()) {
  DrawItem d = item(DrawItem::Shape::Mesh, position, scale, {0.3f, 0.6f, 0.9f, 1.0f});
  d.mesh_path = path;
  return d;
}

// Small frames without ground and shadows unless a test asks for them.
RenderOptions small(int width = 160, int height = 120) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.ground = false;
  o.shadows = false;
  o.shadow_map_size = 512;
  return o;
}

Camera looking_along_y(double distance, double fov_deg = 40.0) {
  Camera c;
  c.eye = Vec3(0.0, -distance, 0.0);
  c.target = Vec3::Zero();
  c.up = Vec3::UnitZ();
  c.fov_deg = fov_deg;
  return c;
}

void expect_near(const Pixel& p, const std::array<int, 3>& want, int tolerance, const std::string& where) {
  EXPECT_NEAR(p.r, want[0], tolerance) << where;
  EXPECT_NEAR(p.g, want[1], tolerance) << where;
  EXPECT_NEAR(p.b, want[2], tolerance) << where;
  EXPECT_EQ(p.a, 255) << where;
}

std::array<int, 3> bytes(const std::array<double, 3>& c) {
  return {shading::to_byte(c[0]), shading::to_byte(c[1]), shading::to_byte(c[2])};
}

std::array<int, 3> background_bytes(const RenderOptions& o) {
  return bytes({o.background[0], o.background[1], o.background[2]});
}

// ---------------------------------------------------------------------------------------------

TEST(GlContext, IsACoreProfileContext) {
  GlContext context;
  EXPECT_NE(context.description().find("Core Profile"), std::string::npos) << context.description();
}

// A red box face straight in front of the camera, lit obliquely from the camera's side.
TEST(Renderer, BoxFaceHasThePredictedColourAndCoversThePredictedRectangle) {
  RenderOptions o = small();
  o.light_direction = Vec3(0.3, 0.8, -0.5);
  Renderer r(o);
  // Face y = -0.25 (normal -y), 1 m wide (x) and 0.6 m high (z), 2.75 m from the eye.
  const DrawItem box = item(DrawItem::Shape::Box, Vec3::Zero(), Vec3(1.0, 0.5, 0.6), {1, 0, 0, 1});
  const Camera camera = looking_along_y(3.0);
  r.draw({box}, camera);
  const Image& image = r.read();
  ASSERT_EQ(image.width, 160);
  ASSERT_EQ(image.height, 120);
  ASSERT_EQ(image.rgba.size(), 160u * 120u * 4u);

  // The centre: n = -y, v = -y (the eye is on the axis), l = -light_direction.
  const auto face = bytes(shading::blinn_phong({1, 0, 0}, -Vec3::UnitY(), -o.light_direction,
                                               camera.eye - Vec3(0, -0.25, 0)));
  EXPECT_GT(face[0], 200);  // a bright red with a little specular white
  EXPECT_LT(face[1], 20);
  for (int y : {58, 59, 60, 61})
    for (int x : {78, 79, 80, 81}) expect_near(at(image, x, y), face, 1, "centre pixel");
  const auto bg = background_bytes(o);
  for (const auto& [x, y] : {std::pair{2, 2}, {157, 2}, {2, 117}, {157, 117}, {20, 60}, {140, 60}, {80, 10}, {80, 110}})
    expect_near(at(image, x, y), bg, 1, "background pixel " + std::to_string(x) + "," + std::to_string(y));

  // Coverage: pixels per metre at the face's distance, from the vertical field of view.
  const double px_per_m = o.height / (2.0 * 2.75 * std::tan(camera.fov_deg * M_PI / 360.0));
  const double left = 0.5 * o.width - 0.5 * px_per_m, right = 0.5 * o.width + 0.5 * px_per_m;
  const double top = 0.5 * o.height - 0.3 * px_per_m, bottom = 0.5 * o.height + 0.3 * px_per_m;
  // Pixel k spans [k, k + 1): the covered ones are those whose centre k + 0.5 is inside.
  const auto first = [](double edge) { return static_cast<int>(std::ceil(edge - 0.5)); };
  const auto last = [](double edge) { return static_cast<int>(std::floor(edge - 0.5)); };
  const int mid_g = (face[1] + bg[1]) / 2;  // green separates the face (≈5) from the background (≈224)
  int x0 = o.width, x1 = -1, y0 = o.height, y1 = -1;
  for (int x = 0; x < o.width; ++x)
    if (at(image, x, 60).g < mid_g) x0 = std::min(x0, x), x1 = std::max(x1, x);
  for (int y = 0; y < o.height; ++y)
    if (at(image, 80, y).g < mid_g) y0 = std::min(y0, y), y1 = std::max(y1, y);
  EXPECT_NEAR(x0, first(left), 1);
  EXPECT_NEAR(x1, last(right), 1);
  EXPECT_NEAR(y0, first(top), 1);
  EXPECT_NEAR(y1, last(bottom), 1);
  // ... and nothing outside that rectangle is drawn.
  long outside = 0;
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x)
      if ((x < x0 - 1 || x > x1 + 1 || y < y0 - 1 || y > y1 + 1) && at(image, x, y).g != at(image, 0, 0).g) ++outside;
  EXPECT_EQ(outside, 0);
}

// The scale acts in the geometry frame, before X_WG's rotation: a 2 m × 0.5 m × 0.6 m box turned
// 90° about z shows its 0.5 m side across the picture and its 2 m side in depth.
TEST(Renderer, ScaleIsAppliedInTheGeometryFrame) {
  RenderOptions o = small();
  o.light_direction = Vec3(0, 1, 0);
  Renderer r(o);
  DrawItem box = item(DrawItem::Shape::Box, Vec3::Zero(), Vec3(2.0, 0.5, 0.6), {1, 0, 0, 1});
  box.X_WG.R = rotation_from_rpy(Vec3(0, 0, M_PI / 2));
  const Camera camera = looking_along_y(3.0);
  r.draw({box}, camera);
  const Image& image = r.read();
  int width = 0, height = 0;
  for (int x = 0; x < o.width; ++x) width += at(image, x, 60).g < 100;
  for (int y = 0; y < o.height; ++y) height += at(image, 80, y).g < 100;
  // The front face is at y = -1 m, 2 m from the eye.
  const double px_per_m = o.height / (2.0 * 2.0 * std::tan(camera.fov_deg * M_PI / 360.0));
  EXPECT_NEAR(width, 0.5 * px_per_m, 1.5);  // ±1 px at each MSAA edge
  EXPECT_NEAR(height, 0.6 * px_per_m, 1.5);
}

TEST(Renderer, RowZeroIsTheTopAndLeftIsLeft) {
  RenderOptions o = small();
  o.light_direction = Vec3(0, 1, 0);  // from the eye: the faces seen are fully lit
  Renderer r(o);
  // Looking along +y with z up: +x is to the right, +z up.
  const DrawItem red = item(DrawItem::Shape::Box, Vec3(-1.2, 0, 0.9), Vec3::Constant(0.5), {1, 0, 0, 1});
  const DrawItem green = item(DrawItem::Shape::Sphere, Vec3(1.2, 0, -0.9), Vec3::Constant(0.5), {0, 1, 0, 1});
  const Camera camera = looking_along_y(6.0, 45.0);
  r.draw({red, green}, camera);
  const Image& image = r.read();
  double rx = 0, ry = 0, gx = 0, gy = 0;
  int nr = 0, ng = 0;
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const Pixel p = at(image, x, y);
      if (p.r > 120 && p.g < 60) rx += x, ry += y, ++nr;
      if (p.g > 120 && p.r < 60) gx += x, gy += y, ++ng;
    }
  ASSERT_GT(nr, 50);
  ASSERT_GT(ng, 50);
  rx /= nr, ry /= nr, gx /= ng, gy /= ng;
  // Centres projected at the front faces' distance (5.75 m; the sphere's silhouette is close).
  const double px_per_m = o.height / (2.0 * 5.75 * std::tan(45.0 * M_PI / 360.0));
  EXPECT_NEAR(rx, 80 - 1.2 * px_per_m, 3);  // red: left ...
  EXPECT_NEAR(ry, 60 - 0.9 * px_per_m, 3);  // ... and in the top rows
  EXPECT_NEAR(gx, 80 + 1.2 * px_per_m, 3);  // green: right, bottom
  EXPECT_NEAR(gy, 60 + 0.9 * px_per_m, 3);
}

TEST(Renderer, ReadBeforeDrawIsTheBackgroundAndFramesRepeatExactly) {
  RenderOptions o = small(64, 48);
  o.ground = true;
  o.shadows = true;
  Renderer r(o);
  const Image& empty = r.read();
  for (const auto& [x, y] : {std::pair{0, 0}, {63, 47}, {32, 24}}) expect_near(at(empty, x, y), background_bytes(o), 1, "empty");
  std::vector<DrawItem> items = {item(DrawItem::Shape::Cylinder, Vec3(0, 0, 0.5), Vec3(0.3, 0.3, 1.0), {0.2f, 0.4f, 0.8f, 1})};
  Camera camera;
  r.draw(items, camera);
  const Image first = r.read();
  r.draw({}, camera);  // a different frame in between
  r.draw(items, camera);
  EXPECT_TRUE(compare_images(first, r.read()).identical());
}

// Renderers of two instances (gl_context.hpp: two copies of Mesa, each with its rasterizer
// threads) drawing at the same time in two threads make the picture one renderer makes alone.
TEST(Renderer, TwoInstancesDrawingAtOnceMakeTheSamePictures) {
  RenderOptions o = small(96, 72);
  o.ground = true;
  o.shadows = true;
  const auto scene = [](int k) {
    return std::vector<DrawItem>{
        item(DrawItem::Shape::Box, Vec3(0.1 * k, 0, 0.5), Vec3(0.6, 0.4, 0.3), {0.8f, 0.3f, 0.2f, 1}),
        item(DrawItem::Shape::Sphere, Vec3(-0.5, 0.2 * k, 0.8), Vec3::Constant(0.4), {0.2f, 0.7f, 0.3f, 1}),
        item(DrawItem::Shape::Cylinder, Vec3(0.6, 0.3, 0.4), Vec3(0.2, 0.2, 0.8), {0.3f, 0.3f, 0.9f, 0.5f})};
  };
  Camera camera;
  camera.eye = Vec3(3, -3, 2);
  camera.target = Vec3(0, 0, 0.5);
  constexpr int kFrames = 12;
  std::vector<Image> alone;
  {
    Renderer r(o);
    EXPECT_EQ(r.gl_instance(), 0);
    for (int k = 0; k < kFrames; ++k) {
      r.draw(scene(k), camera);
      alone.push_back(r.read());
    }
  }
  std::vector<Image> together[2];
  int instance[2] = {-1, -1};
  std::string error[2];
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      try {
        RenderOptions mine = o;
        mine.gl_instance = t;
        Renderer r(mine);
        instance[t] = r.gl_instance();
        for (int k = 0; k < kFrames; ++k) {
          r.draw(scene(k), camera);
          together[t].push_back(r.read());
        }
      } catch (const std::exception& e) {
        error[t] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(error[0], "");
  EXPECT_EQ(error[1], "");
  EXPECT_EQ(instance[0], 0);
#if defined(LOOPSIM_SANITIZED)
  EXPECT_EQ(instance[1], 0) << "the sanitizers' builds keep one copy of Mesa";
#else
  EXPECT_EQ(instance[1], 1) << "libOSMesa could not be loaded a second time (dlmopen)";
#endif
  for (int t = 0; t < 2; ++t) {
    ASSERT_EQ(together[t].size(), std::size_t(kFrames));
    for (int k = 0; k < kFrames; ++k) EXPECT_TRUE(compare_images(alone[k], together[t][k]).identical()) << t << " " << k;
  }
}

// The culling tests' scene: ground and shadows on, a camera 5 m back looking slightly down at a
// 0.6 m box at the origin; the light is the default (−0.4, −0.3, −1).
struct CullingScene {
  RenderOptions options = [] {
    RenderOptions o = small(160, 120);
    o.ground = true;
    o.shadows = true;
    return o;
  }();
  Camera camera = [] {
    Camera c;
    c.eye = Vec3(0, -5, 1.5);
    c.target = Vec3(0, 0, 0.5);
    c.fov_deg = 45;
    return c;
  }();
  DrawItem box = item(DrawItem::Shape::Box, Vec3(0, 0, 0.5), Vec3(0.6, 0.6, 0.6), {0.8f, 0.3f, 0.2f, 1});
  // A fresh renderer's picture of the items, with or without culling, and its counts.
  Image picture(const std::vector<DrawItem>& items, bool culling, Renderer::FrameStats* stats) const {
    RenderOptions o = options;
    o.frustum_culling = culling;
    Renderer r(o);
    r.draw(items, camera);
    *stats = r.stats();
    return r.read();
  }
};

// A sphere above and behind the picture's top edge (36° off the view axis, the vertical half field
// of view 22.5°, its radius 3° of it) is outside the view frustum, but its shadow falls in the
// picture (the light's direction (−0.4, −0.3, −1) takes (0.8, 0.6, 4) to (−0.8, −0.6, 0) on the
// ground, 12.5° off the axis). Culled, it is not drawn in the main pass, yet the picture is the one
// drawn without culling, shadow included; a box straddling the picture's left edge is kept.
TEST(Renderer, ItemsOutsideTheViewAreNotDrawnButStillCastTheirShadows) {
  const CullingScene scene;
  const DrawItem& box = scene.box;
  const DrawItem edge = item(DrawItem::Shape::Box, Vec3(-2.2, 0, 0.5), Vec3(0.6, 0.6, 0.6), {0.2f, 0.3f, 0.8f, 1});
  const DrawItem above = item(DrawItem::Shape::Sphere, Vec3(0.8, 0.6, 4.0), Vec3::Constant(0.6), {0.2f, 0.7f, 0.3f, 1});
  Renderer::FrameStats culled, kept, alone;
  const Image with = scene.picture({box, edge, above}, true, &culled);
  const Image without_culling = scene.picture({box, edge, above}, false, &kept);
  const Image box_only = scene.picture({box, edge}, true, &alone);
  EXPECT_EQ(culled.culled, 1) << "the sphere above, not the box at the edge";
  EXPECT_EQ(kept.culled, 0);
  EXPECT_EQ(culled.triangles, alone.triangles) << "the culled sphere draws nothing in the main pass";
  EXPECT_GT(kept.triangles, culled.triangles);
  EXPECT_EQ(culled.shadow_culled, 0) << "its shadow falls in the picture";
  EXPECT_EQ(culled.shadow_triangles, kept.shadow_triangles);
  EXPECT_TRUE(compare_images(with, without_culling).identical());
  const ImageDifference shadow = compare_images(with, box_only);
  EXPECT_GT(shadow.differing_pixels, 20) << "the sphere's shadow is in the picture";
}

// A sphere 8 m to the left of the picture: the light (−0.4, −0.3, −1) takes its shadow further
// left, so it can shadow nothing in view. It is drawn in neither pass, and the picture — shadow map
// included, which now spans only the casters that matter — is the one without it.
TEST(Renderer, CastersWhoseShadowCannotReachTheViewAreLeftOutOfTheShadowPass) {
  const CullingScene scene;
  const DrawItem left = item(DrawItem::Shape::Sphere, Vec3(-8.0, 0.0, 0.5), Vec3::Constant(0.6), {0.2f, 0.7f, 0.3f, 1});
  Renderer::FrameStats s_alone, s_with;
  const Image alone = scene.picture({scene.box}, true, &s_alone);
  const Image with = scene.picture({scene.box, left}, true, &s_with);
  EXPECT_EQ(s_with.culled, 1);
  EXPECT_EQ(s_with.shadow_culled, 1);
  EXPECT_EQ(s_with.shadow_triangles, s_alone.shadow_triangles);
  EXPECT_TRUE(compare_images(alone, with).identical());
}

TEST(Renderer, TransparentItemsBlendOverOpaqueOnes) {
  RenderOptions o = small();
  o.light_direction = Vec3(0, 1, 0);  // from the eye: n·l = 1 on the faces seen
  Renderer r(o);
  const DrawItem back = item(DrawItem::Shape::Box, Vec3(0, 0.5, 0), Vec3(2, 0.2, 2), {0.9f, 0.1f, 0.1f, 1});
  const DrawItem front = item(DrawItem::Shape::Box, Vec3(0, -0.5, 0), Vec3(1, 0.2, 1), {0.1f, 0.1f, 0.9f, 0.5f});
  const Camera camera = looking_along_y(4.0);
  r.draw({front, back}, camera);  // list order does not matter
  const Pixel p = at(r.read(), 80, 60);
  const Vec3 n = -Vec3::UnitY();
  const auto cb = shading::blinn_phong({0.9, 0.1, 0.1}, n, n, n), cf = shading::blinn_phong({0.1, 0.1, 0.9}, n, n, n);
  // GL blends the 8-bit destination with the float source: one more rounding, ±2.
  expect_near(p, bytes({0.5 * cf[0] + 0.5 * cb[0], 0.5 * cf[1] + 0.5 * cb[1], 0.5 * cf[2] + 0.5 * cb[2]}), 2,
              "blended centre");
}

TEST(Renderer, BadOptionsAndCamerasAreRenderErrors) {
  RenderOptions o = small();
  o.width = 0;
  EXPECT_THROW(Renderer{o}, RenderError);
  Renderer r(small(32, 32));
  Camera c;
  c.target = c.eye;
  EXPECT_THROW(r.draw({}, c), RenderError);
  c = Camera{};
  c.near_m = 0;
  EXPECT_THROW(r.draw({}, c), RenderError);
}

// ---------------------------------------------------------------------------------------------
// The ground and shadows

// Looking straight down on the ground (z = 0) from 8 m; +x right, +y up in the picture.
struct TopView {
  RenderOptions o;
  Camera camera;
  double px_per_m;
  TopView() : o(small(160, 160)) {
    o.ground = true;
    camera.eye = Vec3(0, 0, 8);
    camera.target = Vec3::Zero();
    camera.up = Vec3::UnitY();
    camera.fov_deg = 50;
    px_per_m = o.height / (2.0 * 8.0 * std::tan(25.0 * M_PI / 180.0));
  }
  // The pixel of a ground point (x, y, 0).
  Pixel ground(const Image& image, double x, double y) const {
    return at(image, static_cast<int>(std::floor(80 + x * px_per_m)), static_cast<int>(std::floor(80 - y * px_per_m)));
  }
};

TEST(Ground, CheckerTilesHaveTheirTwoColours) {
  TopView v;
  v.o.light_direction = Vec3(0, 0, -1);  // n·l = 1: the tile colour itself (ambient + diffuse = 1)
  Renderer r(v.o);
  r.draw({}, v.camera);
  const Image& image = r.read();
  const auto light = bytes({shading::kCheckerLight[0], shading::kCheckerLight[1], shading::kCheckerLight[2]});
  const auto dark = bytes({shading::kCheckerDark[0], shading::kCheckerDark[1], shading::kCheckerDark[2]});
  // Tile centres: neighbours alternate, diagonal neighbours agree.
  const Pixel a = v.ground(image, 0.5, 0.5), b = v.ground(image, 1.5, 0.5), c = v.ground(image, 1.5, 1.5),
              d = v.ground(image, -0.5, -0.5);
  const bool a_light = std::abs(a.r - light[0]) <= 1;
  expect_near(a, a_light ? light : dark, 1, "tile (0, 0)");
  expect_near(b, a_light ? dark : light, 1, "tile (1, 0)");
  expect_near(c, a_light ? light : dark, 1, "tile (1, 1)");
  expect_near(d, a_light ? light : dark, 1, "tile (-1, -1)");
}

TEST(Ground, ASphereCastsItsShadowWhereTheLightSaysAndNowhereElse) {
  TopView v;
  v.o.light_direction = Vec3(1, 0, -1);  // shines towards +x and down at 45°
  v.o.shadows = true;
  const DrawItem ball = item(DrawItem::Shape::Sphere, Vec3(-1.5, 0.5, 1.0), Vec3::Constant(0.8), {0.8f, 0.8f, 0.8f, 1});
  Renderer lit(v.o);
  lit.draw({ball}, v.camera);
  const Image with = lit.read();
  RenderOptions no = v.o;
  no.shadows = false;
  Renderer unlit(no);
  unlit.draw({ball}, v.camera);
  const Image without = unlit.read();

  // The shadow's centre: the sphere's centre moved along the light to z = 0, i.e. 1 m along +x.
  const Pixel in = v.ground(with, -0.5, 0.5), ref = v.ground(without, -0.5, 0.5);
  // In shadow only the ambient term remains: base · ambient against base · (ambient + diffuse n·l).
  const double ndl = std::sqrt(0.5);
  const double ratio = shading::kAmbient / (shading::kAmbient + shading::kDiffuse * ndl);
  EXPECT_NEAR(in.r, ref.r * ratio, 2);
  EXPECT_NEAR(in.g, ref.g * ratio, 2);
  EXPECT_NEAR(in.b, ref.b * ratio, 2);
  EXPECT_LT(brightness(in), 0.6 * brightness(ref));
  // Away from the shadow (and from the sphere itself) shadows change nothing: no acne, no leaks.
  long changed = 0, far = 0;
  for (int y = 0; y < with.height; ++y)
    for (int x = 0; x < with.width; ++x) {
      const double wx = (x + 0.5 - 80) / v.px_per_m, wy = (80 - y - 0.5) / v.px_per_m;
      if (std::hypot(wx - (-0.5), wy - 0.5) < 1.0 || std::hypot(wx - (-1.5), wy - 0.5) < 0.8) continue;
      ++far;
      const Pixel p = at(with, x, y), q = at(without, x, y);
      changed += std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b)}) > 1;
    }
  EXPECT_GT(far, 10000);
  EXPECT_EQ(changed, 0);
  // The shadow is an ellipse of semi-axes 0.4 m and 0.4·√2 m; what differs is about that much.
  const double ellipse = M_PI * 0.4 * 0.4 * std::sqrt(2.0) * v.px_per_m * v.px_per_m;
  const long differing = compare_images(with, without, 1).differing_pixels;
  EXPECT_GT(differing, 0.7 * ellipse);
  EXPECT_LT(differing, 1.5 * ellipse);
}

// ---------------------------------------------------------------------------------------------
// Meshes

TEST(Meshes, StlObjAndDaeLoadWithTheirGeometry) {
  MeshCache cache;
  const auto stl = cache.get(render_data("tetra.stl"));
  EXPECT_EQ(stl->triangle_count(), 4u);
  EXPECT_TRUE(stl->min.isApprox(Vec3::Zero()) && stl->max.isApprox(Vec3::Ones()));
  const auto obj = cache.get(render_data("cube.obj"));
  EXPECT_EQ(obj->triangle_count(), 12u);   // six quads, triangulated
  EXPECT_EQ(obj->vertex_count(), 24u);     // flat normals at the 90° edges: four corners per face
  EXPECT_TRUE(obj->min.isApprox(Vec3::Constant(-0.5)) && obj->max.isApprox(Vec3::Constant(0.5)));
  const auto dae = cache.get(render_data("tetra.dae"));
  EXPECT_EQ(dae->triangle_count(), 4u);
  // <unit meter="0.5"> applied, Z_UP kept as written (not turned to assimp's Y up).
  EXPECT_TRUE(dae->min.isApprox(Vec3::Zero(), 1e-6) && dae->max.isApprox(Vec3::Ones(), 1e-6))
      << dae->min.transpose() << " / " << dae->max.transpose();
  // Every normal is a unit vector (the STL's zero facet normal was regenerated).
  for (const auto* m : {stl.get(), obj.get(), dae.get()})
    for (std::size_t i = 0; i < m->vertices.size(); i += 6)
      EXPECT_NEAR(Eigen::Vector3f(m->vertices[i + 3], m->vertices[i + 4], m->vertices[i + 5]).norm(), 1.0f, 1e-4f);
  EXPECT_EQ(cache.load_count(), 3);
  EXPECT_EQ(cache.size(), 3u);
}

// The node tree's transforms are applied by the loader (not by assimp's PreTransformVertices,
// which crashes on some real files): tetra.dae's tetrahedron placed twice in one file, once by a
// node translated 3 file units along x, once by its child that mirrors x and moves −4 (in A's
// frame). In metres (<unit> 0.5): x from 1.5 to 2.5 and from −1.5 to −0.5, y and z from 0 to 1,
// the two apart. The mirrored copy's winding is
// reversed with it, so both stay outward and the mesh is closed; its normals stay unit vectors
// pointing out of their solid.
TEST(Meshes, NodeTransformsPlaceEveryInstanceAndMirroringKeepsTheWindingOutward) {
  std::ifstream in(render_data("tetra.dae"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string node = "<node id=\"tetra\" name=\"tetra\">\n        <instance_geometry url=\"#tetra-mesh\"/>\n      </node>";
  const std::size_t at = text.find(node);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, node.size(),
               "<node id=\"a\" name=\"a\"><matrix>1 0 0 3 0 1 0 0 0 0 1 0 0 0 0 1</matrix>"
               "<instance_geometry url=\"#tetra-mesh\"/>"
               "<node id=\"b\" name=\"b\"><matrix>-1 0 0 -4 0 1 0 0 0 0 1 0 0 0 0 1</matrix>"
               "<instance_geometry url=\"#tetra-mesh\"/></node></node>");
  const auto path = std::filesystem::temp_directory_path() / ("loopsim-two-tetra-" + std::to_string(::getpid()) + ".dae");
  std::ofstream(path) << text;
  MeshCache cache;
  const auto m = cache.get(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(m->triangle_count(), 8u);
  EXPECT_TRUE(m->min.isApprox(Vec3(-1.5, 0, 0), 1e-6) && m->max.isApprox(Vec3(2.5, 1, 1), 1e-6))
      << m->min.transpose() << " / " << m->max.transpose();
  EXPECT_TRUE(m->closed);
  for (std::size_t t = 0; t < m->indices.size(); t += 3) {
    const float* v = &m->vertices[6 * m->indices[t]];
    const Eigen::Vector3f a(v[0], v[1], v[2]);
    const Eigen::Vector3f b(&m->vertices[6 * m->indices[t + 1]]), c(&m->vertices[6 * m->indices[t + 2]]);
    const Eigen::Vector3f centre = (a + b + c).x() > 0.0f ? Eigen::Vector3f(1.75f, 0.25f, 0.25f)
                                                            : Eigen::Vector3f(-0.75f, 0.25f, 0.25f);
    const Eigen::Vector3f face = (b - a).cross(c - a);
    EXPECT_GT(face.dot((a + b + c) / 3.0f - centre), 0.0f) << "triangle " << t / 3 << " wound inwards";
    for (int k = 0; k < 3; ++k) {
      const float* n = &m->vertices[6 * m->indices[t + k] + 3];
      EXPECT_NEAR(Eigen::Vector3f(n[0], n[1], n[2]).norm(), 1.0f, 1e-4f);
    }
  }
}

// A UV sphere of 2·n² triangles (radius 0.5 m) as an OBJ file in a temporary folder (one per n:
// the renderers share one mesh cache by path).
std::string fine_sphere_obj(int n) {
  const auto path = std::filesystem::temp_directory_path() / ("loopsim-fine-sphere-" + std::to_string(n) + "-" + std::to_string(::getpid()) + ".obj");
  std::ofstream f(path);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double th = M_PI * i / n, ph = M_PI * j / n;
      const bool pole = i == 0 || i == n;  // one point, written the same for every j (a closed mesh)
      f << "v " << (pole ? 0.0 : 0.5 * std::sin(th) * std::cos(ph)) << ' ' << (pole ? 0.0 : 0.5 * std::sin(th) * std::sin(ph))
        << ' ' << (i == 0 ? 0.5 : i == n ? -0.5 : 0.5 * std::cos(th)) << "\n";
    }
  auto id = [&](int i, int j) { return 1 + i * 2 * n + (j % (2 * n)); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      f << "f " << id(i, j) << ' ' << id(i + 1, j) << ' ' << id(i + 1, j + 1) << "\n";
      f << "f " << id(i, j) << ' ' << id(i + 1, j + 1) << ' ' << id(i, j + 1) << "\n";
    }
  return path.string();
}

// closed_outward against meshes whose topology is known: the test files (a cube with split
// normals at its edges, tetrahedra) and the sphere are closed solids; the same triangles reversed
// (inward), with one face missing (a border), with a face doubled (an edge used twice one way),
// a sheet drawn from both sides (its edges pair up, its volume is zero), and two solids one of
// which is wound inwards are not.
TEST(Meshes, ClosedSolidsAreToldFromOpenInwardAndFlatMeshes) {
  MeshCache cache;
  for (const char* file : {"cube.obj", "tetra.stl", "tetra.dae"}) EXPECT_TRUE(cache.get(render_data(file))->closed) << file;
  const std::string sphere = fine_sphere_obj(12);
  const auto ball = cache.get(sphere);
  EXPECT_TRUE(ball->closed);
  std::filesystem::remove(sphere);
  const auto cube = cache.get(render_data("cube.obj"));
  std::vector<std::uint32_t> idx = cube->indices;
  EXPECT_TRUE(closed_outward(cube->vertices, idx));
  std::vector<std::uint32_t> inward = idx;
  for (std::size_t t = 0; t < inward.size(); t += 3) std::swap(inward[t + 1], inward[t + 2]);
  EXPECT_FALSE(closed_outward(cube->vertices, inward));
  EXPECT_FALSE(closed_outward(cube->vertices, std::vector<std::uint32_t>(idx.begin() + 6, idx.end())));  // one face fewer
  std::vector<std::uint32_t> doubled = idx;
  doubled.insert(doubled.end(), idx.begin(), idx.begin() + 3);
  EXPECT_FALSE(closed_outward(cube->vertices, doubled));
  std::vector<std::uint32_t> sheet(idx.begin(), idx.begin() + 6);  // one face, both windings
  for (std::size_t t = 0; t < 6; t += 3) sheet.insert(sheet.end(), {idx[t], idx[t + 2], idx[t + 1]});
  EXPECT_FALSE(closed_outward(cube->vertices, sheet));
  // Two solids: a second, half-size cube beside the first, wound outwards (closed) or inwards (not
  // closed, though the total volume, 1 − 1/8, is positive: each component must be).
  std::vector<float> two = cube->vertices;
  for (std::size_t k = 0; k < cube->vertices.size(); k += 6)
    two.insert(two.end(), {0.5f * cube->vertices[k] + 3.0f, 0.5f * cube->vertices[k + 1], 0.5f * cube->vertices[k + 2],
                           cube->vertices[k + 3], cube->vertices[k + 4], cube->vertices[k + 5]});
  const auto n = static_cast<std::uint32_t>(cube->vertex_count());
  std::vector<std::uint32_t> both = idx, mixed = idx;
  for (std::uint32_t k : idx) both.push_back(k + n);
  for (std::uint32_t k : inward) mixed.push_back(k + n);
  EXPECT_TRUE(closed_outward(two, both));
  EXPECT_FALSE(closed_outward(two, mixed));
  EXPECT_FALSE(closed_outward(cube->vertices, {}));
  EXPECT_FALSE(closed_outward(cube->vertices, {0, 1, 99999}));  // an index past the vertices
}

// A closed mesh is drawn with its back faces culled and stores its back faces in the shadow map;
// the same sphere with one triangle added inside it (invisible, but it makes the mesh open) is
// drawn from both sides. The pictures agree within the golden images' tolerance (16 levels, 0.5 %
// of the pixels), shadows and ground included.
TEST(Meshes, CullingAClosedMeshDoesNotChangeThePicture) {
  const std::string closed = fine_sphere_obj(40);
  const std::string open = closed + ".open.obj";
  {
    std::ifstream in(closed);
    std::ofstream out(open);
    out << in.rdbuf() << "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf -3 -2 -1\n";
  }
  MeshCache cache;
  ASSERT_TRUE(cache.get(closed)->closed);
  ASSERT_FALSE(cache.get(open)->closed);
  RenderOptions o = small(320, 240);
  o.shadows = true;
  o.ground = true;
  o.ground_height = -0.5;
  Camera camera = looking_along_y(3.0);
  camera.eye += Vec3(1.0, 0.0, 1.2);
  Renderer culled(o), both(o);
  culled.draw({mesh_item(closed, Vec3::Zero())}, camera);
  both.draw({mesh_item(open, Vec3::Zero())}, camera);
  const ImageDifference d = compare_images(culled.read(), both.read(), 16);
  EXPECT_LE(d.differing_pixels, 0.005 * o.width * o.height) << "max channel difference " << d.max_channel_difference;
  std::filesystem::remove(closed);
  std::filesystem::remove(open);
}

TEST(Meshes, AreLoadedOncePerPath) {
  MeshCache cache;
  const auto a = cache.get(render_data("cube.obj"));
  const auto b = cache.get(render_data("cube.obj"));
  const auto c = cache.get(render_data("../render/./cube.obj"));  // the same file, spelled differently
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(a.get(), c.get());
  EXPECT_EQ(cache.load_count(), 1);

  // Through renderers: the shared cache parses each file once, however many frames and renderers.
  const int before = MeshCache::shared().load_count();
  const std::vector<DrawItem> items = {mesh_item(render_data("tetra.stl"), Vec3(-1.5, 0, -0.5)),
                                       mesh_item(render_data("cube.obj"), Vec3(0, 0, 0)),
                                       mesh_item(render_data("tetra.dae"), Vec3(1.0, 0, -0.5))};
  const bool already = MeshCache::shared().size() > 0;  // another test in this process may have loaded them
  Renderer r1(small());
  r1.draw(items, looking_along_y(5.0));
  r1.draw(items, looking_along_y(5.0));
  Renderer r2(small());
  r2.draw(items, looking_along_y(5.0));
  EXPECT_LE(MeshCache::shared().load_count() - before, 3);
  if (!already) {
    EXPECT_EQ(MeshCache::shared().load_count() - before, 3);
  }
  const int after = MeshCache::shared().load_count();
  r2.draw(items, looking_along_y(5.0));
  EXPECT_EQ(MeshCache::shared().load_count(), after);
}

TEST(Meshes, RenderWhereTheyAreAndAnObjCubeLooksLikeABox) {
  const RenderOptions o = small();
  Renderer r(o);
  const Camera camera = looking_along_y(5.0);
  // Each mesh alone: something is drawn, around the projection of its position.
  for (const auto& [file, x] : {std::pair{"tetra.stl", -1.5}, {"cube.obj", 0.0}, {"tetra.dae", 1.0}}) {
    r.draw({mesh_item(render_data(file), Vec3(x, 0, -0.3))}, camera);
    const Image& image = r.read();
    long drawn = 0;
    double cx = 0;
    for (int y = 0; y < o.height; ++y)
      for (int px = 0; px < o.width; ++px)
        if (at(image, px, y).r < 150) drawn++, cx += px;  // the mesh blue against the light background
    ASSERT_GT(drawn, 100) << file;
    // The cube is centred on its origin; the tetrahedra's silhouette centroid is a third of their
    // 1 m edges off theirs. ±0.35 m: the meshes' positions are 1 m and more apart.
    const double px_per_m = o.height / (2.0 * 5.0 * std::tan(40.0 * M_PI / 360.0));
    EXPECT_NEAR(cx / drawn, 80 + (x + (std::string(file) == "cube.obj" ? 0.0 : 0.3)) * px_per_m, 0.35 * px_per_m)
        << file;
  }
  // The OBJ unit cube against the unit box primitive, both scaled non-uniformly (the URDF mesh
  // scale and the box size enter the same way): the same picture.
  DrawItem box = mesh_item("", Vec3(0.2, 0, 0.1), Vec3(1.4, 0.6, 0.9));
  box.shape = DrawItem::Shape::Box;
  box.X_WG.R = rotation_from_rpy(Vec3(0.3, 0.2, 0.5));
  DrawItem cube = mesh_item(render_data("cube.obj"), box.X_WG.p, box.scale);
  cube.X_WG.R = box.X_WG.R;
  r.draw({box}, camera);
  const Image a = r.read();
  r.draw({cube}, camera);
  const ImageDifference d = compare_images(a, r.read(), 2);
  EXPECT_EQ(d.differing_pixels, 0) << "max channel difference " << d.max_channel_difference;
}

// The same items drawn with and without level of detail (320×240, shadows, ground 0.5 m below),
// the two pictures compared at the golden tolerance's 16 levels; the renderers' triangle counts.
struct LodComparison {
  ImageDifference difference;
  Renderer::FrameStats with_lod, without;
};
LodComparison compare_level_of_detail(const std::vector<DrawItem>& items, const Camera& camera) {
  RenderOptions o = small(320, 240);
  o.shadows = true;
  o.ground = true;
  o.ground_height = -0.5;
  Renderer lod(o);
  o.level_of_detail = false;
  Renderer full(o);
  lod.draw(items, camera);
  full.draw(items, camera);
  return {compare_images(lod.read(), full.read(), 16), lod.stats(), full.stats()};
}

// The level of detail is invisible: a 160 000-triangle sphere 1 m across, seen from 0.8 and 3 m
// through a 40° lens and from 30 and 150 m through an 8° one, gives the picture of the full mesh
// within the golden images' tolerance (16 levels, 0.5 % of the pixels) at each distance — and the
// chain is used: no step out draws more triangles, and the farthest draws at most 1/32 of the mesh
// (the chain's second level is a quarter of the first, an eighth of the mesh).
TEST(Meshes, LevelOfDetailDoesNotChangeThePicture) {
  const std::string sphere = fine_sphere_obj(200);
  long previous = -1, full_mesh = 0;
  for (double distance : {0.8, 3.0, 30.0, 150.0}) {
    const LodComparison c =
        compare_level_of_detail({mesh_item(sphere, Vec3::Zero())}, looking_along_y(distance, distance > 10 ? 8.0 : 40.0));
    EXPECT_LE(c.difference.differing_pixels, 320 * 240 / 200)
        << "distance " << distance << ": max channel difference " << c.difference.max_channel_difference;
    const long drawn = c.with_lod.triangles - 2;  // less the ground's two
    full_mesh = c.without.triangles - 2;
    std::printf("distance %5.1f m: %6ld of %ld triangles\n", distance, drawn, full_mesh);
    if (previous >= 0) {
      EXPECT_LE(drawn, previous) << "distance " << distance;
    }
    previous = drawn;
  }
  EXPECT_EQ(full_mesh, 160000);
  EXPECT_LE(32 * previous, full_mesh);
  std::filesystem::remove(sphere);
}

// Cylinders and spheres have coarser versions too (32, 16 and 8 segments; 24, 12 and 8 slices),
// chosen by the same rule: a link 4 cm thick and a 6 cm ball, close up and 40 m away through a 4°
// lens (half a pixel 5.8 mm there; the coarsest versions deviate by 1.6 and 3.7 mm), give the
// picture drawn at full resolution within the golden tolerance, and far away draw the 8-segment
// cylinder (32 triangles instead of 128) and the 8-slice sphere (80 instead of 720).
TEST(Meshes, PrimitivesTakeCoarserVersionsWhereTheDifferenceIsInvisible) {
  const std::vector<DrawItem> items = {
      item(DrawItem::Shape::Cylinder, Vec3(-0.2, 0, 0), Vec3(0.04, 0.04, 0.8), {0.8f, 0.3f, 0.2f, 1.0f}),
      item(DrawItem::Shape::Sphere, Vec3(0.2, 0, 0), Vec3::Constant(0.06), {0.2f, 0.7f, 0.3f, 1.0f})};
  for (double distance : {1.5, 40.0}) {
    const LodComparison c = compare_level_of_detail(items, looking_along_y(distance, distance > 10 ? 4.0 : 40.0));
    EXPECT_LE(c.difference.differing_pixels, 320 * 240 / 200)
        << "distance " << distance << ": max channel difference " << c.difference.max_channel_difference;
    EXPECT_EQ(c.without.triangles, 128 + 720 + 2);  // the ground's 2 too
    if (distance > 10) {
      EXPECT_EQ(c.with_lod.triangles, 32 + 80 + 2);
    }
  }
}

TEST(Meshes, AMissingFileIsARenderErrorNamingThePath) {
  const std::string missing = render_data("no_such_mesh.stl");
  Renderer r(small(32, 32));
  try {
    r.draw({mesh_item(missing, Vec3::Zero())}, looking_along_y(3.0));
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  // A file that is not a mesh names its path too.
  try {
    MeshCache().get(render_data("../double_pendulum.urdf"));
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("double_pendulum.urdf"), std::string::npos) << e.what();
  }
  // The renderer still works after the error.
  r.draw({item(DrawItem::Shape::Box, Vec3::Zero(), Vec3::Ones(), {1, 0, 0, 1})}, looking_along_y(3.0));
  EXPECT_LT(at(r.read(), 16, 16).g, 100);
}

// ---------------------------------------------------------------------------------------------
// PNG

Image random_image(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  Image image;
  image.width = w;
  image.height = h;
  image.rgba.resize(std::size_t(w) * h * 4);
  for (auto& b : image.rgba) b = static_cast<std::uint8_t>(rng() & 0xff);
  return image;
}

TEST(Png, RoundTripsRandomPixelsExactly) {
  for (int level = 0; level <= 9; ++level) {
    const Image image = random_image(37, 23, 7u + level);  // odd sizes: no row padding assumptions
    const fs::path file = temp_file("random_" + std::to_string(level) + ".png");
    write_png(file.string(), image, level);
    const Image back = read_png(file.string());
    EXPECT_EQ(back.width, 37);
    EXPECT_EQ(back.height, 23);
    EXPECT_EQ(back.rgba, image.rgba) << "compression " << level;
    fs::remove(file);
  }
}

// An image handed over (write_png(path, Image&&), as figures are) has its rows filtered in its own
// buffer; the file must be byte for byte the one written from a copy that is kept. Opaque (RGB
// rows, shorter, written forwards) and translucent (RGBA rows, longer, moved backwards), on sizes
// down to one pixel wide and one row high where the in-place copy's source and target meet.
TEST(Png, AnImageHandedOverIsWrittenAsTheSameFile) {
  auto bytes = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  for (const auto& [w, h] : {std::pair{41, 19}, std::pair{1, 7}, std::pair{9, 1}, std::pair{1, 1}})
    for (bool opaque : {true, false}) {
      SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + (opaque ? " opaque" : " translucent"));
      Image image = random_image(w, h, 11u);
      if (opaque)
        for (std::size_t k = 3; k < image.rgba.size(); k += 4) image.rgba[k] = 255;
      const fs::path kept = temp_file("kept.png"), given = temp_file("given.png");
      write_png(kept.string(), image, 6);
      Image copy = image;
      write_png(given.string(), std::move(copy), 6);
      EXPECT_EQ(bytes(kept), bytes(given));
      EXPECT_EQ(read_png(given.string()).rgba, image.rgba);
      fs::remove(kept);
      fs::remove(given);
    }
}

// An opaque image (every alpha 255, as frames are) is stored as 8-bit RGB — byte 25 of the file is
// the IHDR colour type, 2 for RGB, 6 for RGBA — and reads back as the same RGBA; one pixel with
// alpha below 255 keeps the file RGBA.
TEST(Png, OpaqueImagesAreStoredAsRgbAndReadBackUnchanged) {
  for (bool opaque : {true, false}) {
    Image image = random_image(41, 19, 3u);
    for (std::size_t k = 3; k < image.rgba.size(); k += 4) image.rgba[k] = 255;
    if (!opaque) image.rgba[4 * 100 + 3] = 254;
    const fs::path file = temp_file(opaque ? "opaque.png" : "translucent.png");
    write_png(file.string(), image, 1);
    std::ifstream in(file, std::ios::binary);
    std::vector<char> head(26);
    in.read(head.data(), 26);
    EXPECT_EQ(int(head[25]), opaque ? 2 : 6);
    EXPECT_EQ(read_png(file.string()).rgba, image.rgba);
    fs::remove(file);
  }
}

// The file's structure checked with zlib, which loopsim's writer does not use (it compresses with
// libdeflate): the signature, IHDR, IDAT and IEND each with the CRC-32 zlib computes, and the
// IDAT stream inflated by zlib to the rows of the image, each with filter byte 0. Level 0 stores
// the rows; levels 1 and 9 compress a smooth image (a frame's gradients) below that.
TEST(Png, ChunksCrcsAndTheDeflateStreamAreWhatZlibReads) {
  Image image;
  image.width = 64;
  image.height = 48;
  image.rgba.resize(64 * 48 * 4);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      std::uint8_t* p = image.rgba.data() + 4 * (y * 64 + x);
      p[0] = std::uint8_t(4 * x), p[1] = std::uint8_t(5 * y), p[2] = std::uint8_t(x < 32 ? 40 : 200), p[3] = 255;
    }
  std::vector<std::size_t> sizes;
  for (int level : {0, 1, 9}) {
    const fs::path file = temp_file("chunks_" + std::to_string(level) + ".png");
    write_png(file.string(), image, level);
    std::ifstream in(file, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    sizes.push_back(bytes.size());
    ASSERT_GE(bytes.size(), 8u);
    EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 8),
              (std::vector<std::uint8_t>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'}));
    const auto be32 = [&](std::size_t at) {
      return std::uint32_t(bytes[at]) << 24 | std::uint32_t(bytes[at + 1]) << 16 | std::uint32_t(bytes[at + 2]) << 8 | bytes[at + 3];
    };
    std::vector<std::string> types;
    std::vector<std::uint8_t> idat;
    for (std::size_t at = 8; at < bytes.size();) {
      ASSERT_LE(at + 12, bytes.size());
      const std::uint32_t n = be32(at);
      ASSERT_LE(at + 12 + n, bytes.size());
      types.emplace_back(reinterpret_cast<const char*>(&bytes[at + 4]), 4);
      EXPECT_EQ(be32(at + 8 + n), crc32(0, &bytes[at + 4], 4 + n)) << types.back();
      if (types.back() == "IHDR") {
        EXPECT_EQ(be32(at + 8), 64u);
        EXPECT_EQ(be32(at + 12), 48u);
        EXPECT_EQ(int(bytes[at + 16]), 8);  // bit depth
        EXPECT_EQ(int(bytes[at + 17]), 2);  // RGB
      }
      if (types.back() == "IDAT") idat.insert(idat.end(), &bytes[at + 8], &bytes[at + 8] + n);
      at += 12 + n;
    }
    EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
    std::vector<std::uint8_t> raw(48 * (1 + 64 * 3) + 1);
    uLongf raw_size = raw.size();
    ASSERT_EQ(uncompress(raw.data(), &raw_size, idat.data(), idat.size()), Z_OK) << "level " << level;
    ASSERT_EQ(raw_size, 48u * (1 + 64 * 3));
    for (int y = 0; y < 48; ++y) {
      const std::uint8_t* row = raw.data() + y * (1 + 64 * 3);
      EXPECT_EQ(int(row[0]), 0) << "row " << y;
      for (int x = 0; x < 64; ++x)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(row[1 + 3 * x + c], image.rgba[4 * (y * 64 + x) + c]) << x << "," << y;
    }
    fs::remove(file);
  }
  EXPECT_GT(sizes[0], 48u * (1 + 64 * 3));  // stored: the rows and the format's bytes
  EXPECT_LT(sizes[1], sizes[0]);
  EXPECT_LT(sizes[2], sizes[0]);
}

// A write that fails (a full disk) is an error, not a short file reported as written.
TEST(Png, AFullDiskIsAnError) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  EXPECT_THROW(write_png("/dev/full", random_image(64, 64, 2), 1), RenderError);
}

// Writes an 8-bit PNG of another colour type with libpng directly.
void write_other_png(const fs::path& file, int color_type, int w, int h, const std::vector<std::uint8_t>& rows,
                     int channels) {
  std::FILE* f = std::fopen(file.c_str(), "wb");
  ASSERT_TRUE(f);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_IHDR(png, info, w, h, 8, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_color palette[2] = {{10, 20, 30}, {200, 100, 50}};
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_PLTE(png, info, palette, 2);
  png_write_info(png, info);
  for (int y = 0; y < h; ++y) png_write_row(png, rows.data() + std::size_t(y) * w * channels);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
}

TEST(Png, ReadsGreyPaletteAndRgbFilesAsRgba) {
  const fs::path grey = temp_file("grey.png"), pal = temp_file("palette.png"), rgb = temp_file("rgb.png");
  write_other_png(grey, PNG_COLOR_TYPE_GRAY, 2, 1, {0, 128}, 1);
  write_other_png(pal, PNG_COLOR_TYPE_PALETTE, 2, 1, {1, 0}, 1);
  write_other_png(rgb, PNG_COLOR_TYPE_RGB, 2, 1, {1, 2, 3, 4, 5, 6}, 3);
  EXPECT_EQ(read_png(grey.string()).rgba, (std::vector<std::uint8_t>{0, 0, 0, 255, 128, 128, 128, 255}));
  EXPECT_EQ(read_png(pal.string()).rgba, (std::vector<std::uint8_t>{200, 100, 50, 255, 10, 20, 30, 255}));
  EXPECT_EQ(read_png(rgb.string()).rgba, (std::vector<std::uint8_t>{1, 2, 3, 255, 4, 5, 6, 255}));
  for (const auto& f : {grey, pal, rgb}) fs::remove(f);
}

TEST(Png, ErrorsNameThePath) {
  const std::string nowhere = (temp_file("no_dir") / "frame.png").string();
  try {
    write_png(nowhere, random_image(4, 4, 1));
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere), std::string::npos) << e.what();
  }
  const std::string not_png = test::data("double_pendulum.urdf");
  try {
    read_png(not_png);
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(not_png), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_png(nowhere), RenderError);
  Image bad;
  bad.width = 3;
  bad.height = 3;  // no pixels
  EXPECT_THROW(write_png(temp_file("bad.png").string(), bad), RenderError);
}

// ---------------------------------------------------------------------------------------------
// Image comparison and the overlay

TEST(ImageDiff, IdenticalAndDifferentImages) {
  const Image a = random_image(16, 8, 3);
  ImageDifference d = compare_images(a, a);
  EXPECT_TRUE(d.identical());
  EXPECT_EQ(d.differing_pixels, 0);
  EXPECT_EQ(d.pixels, 128);
  Image b = a;
  b.rgba[(3 * 16 + 5) * 4 + 1] ^= 0x0a;  // pixel (5, 3), green, by up to 10 levels
  const int delta = std::abs(int(a.rgba[(3 * 16 + 5) * 4 + 1]) - int(b.rgba[(3 * 16 + 5) * 4 + 1]));
  d = compare_images(a, b, 0);
  EXPECT_EQ(d.max_channel_difference, delta);
  EXPECT_EQ(d.differing_pixels, 1);
  EXPECT_EQ(compare_images(a, b, delta).differing_pixels, 0);  // not beyond the threshold
  const Image diff = diff_image(a, b);
  EXPECT_EQ(at(diff, 5, 3).r, std::min(255, 128 + 4 * delta));
  EXPECT_EQ(at(diff, 5, 3).g, 0);
  EXPECT_EQ(at(diff, 4, 3).r, at(diff, 4, 3).g);  // equal pixels: grey
  const fs::path file = temp_file("diff.png");
  write_diff_image(file.string(), a, b);
  EXPECT_EQ(read_png(file.string()).rgba, diff.rgba);
  fs::remove(file);
  EXPECT_THROW(compare_images(a, random_image(8, 16, 3)), RenderError);
}

Image uniform_image(int w, int h, std::uint8_t value) {
  Image image;
  image.width = w;
  image.height = h;
  image.rgba.assign(std::size_t(w) * h * 4, value);
  return image;
}

// The box of changed pixels: {x0, y0, x1, y1} inclusive, or x1 < x0 when nothing changed.
std::array<int, 4> changed_box(const Image& a, const Image& b) {
  std::array<int, 4> box{a.width, a.height, -1, -1};
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      if (std::memcmp(&a.rgba[(std::size_t(y) * a.width + x) * 4], &b.rgba[(std::size_t(y) * a.width + x) * 4], 4))
        box = {std::min(box[0], x), std::min(box[1], y), std::max(box[2], x), std::max(box[3], y)};
  return box;
}

TEST(Overlay, TextChangesPixelsInItsCornerOnly) {
  const Image blank = uniform_image(200, 100, 230);
  Image image = blank;
  const std::string text = "t = 1.23 s";
  const TextSize size = text_size(text, 2);
  EXPECT_EQ(size.width, (10 * kGlyphAdvance - 1) * 2);
  EXPECT_EQ(size.height, kGlyphHeight * 2);
  draw_text(image, 8, 8, text, {20, 20, 20, 255}, 2);
  const auto box = changed_box(blank, image);
  ASSERT_GE(box[2], box[0]) << "nothing drawn";
  EXPECT_GE(box[0], 8);
  EXPECT_GE(box[1], 8);
  EXPECT_LT(box[2], 8 + size.width);
  EXPECT_LT(box[3], 8 + size.height);
  EXPECT_GT(box[2], 8 + size.width / 2);  // the text spans its box
  EXPECT_EQ(at(image, 10, 8).r, 20);   // 't': its stem is the second column from the top row ...
  EXPECT_EQ(at(image, 8, 8).r, 230);   // ... the first column starts two rows lower
  EXPECT_EQ(at(image, 8, 12).r, 20);
  // A channel value right-aligned in the top-right corner.
  Image right = blank;
  const std::string value = "crank.qd = -3.142 (rad/s) 100%";
  const TextSize vs = text_size(value, 1);
  draw_text(right, 200 - 4 - vs.width, 4, value, {200, 0, 0, 255}, 1);
  const auto rbox = changed_box(blank, right);
  EXPECT_GE(rbox[0], 200 - 4 - vs.width);
  EXPECT_LE(rbox[2], 200 - 5);
  EXPECT_LE(rbox[3], 4 + vs.height - 1);
  // Clipped at the image's edges without harm; unknown characters draw as '?'.
  Image clip = blank;
  draw_text(clip, 195, 95, "WWW", {0, 0, 0, 255}, 3);
  draw_text(clip, -10, -10, "WWW", {0, 0, 0, 255}, 3);
  Image q1 = blank, q2 = blank;
  draw_text(q1, 0, 0, "\x01", {0, 0, 0, 255});
  draw_text(q2, 0, 0, "?", {0, 0, 0, 255});
  EXPECT_EQ(q1.rgba, q2.rgba);
}

TEST(Overlay, EveryPrintableCharacterHasAGlyph) {
  const Image blank = uniform_image(8, 10, 255);
  Image question = blank;
  draw_text(question, 1, 1, "?", {0, 0, 0, 255});
  for (int c = 33; c < 127; ++c) {
    Image image = blank;
    draw_text(image, 1, 1, std::string(1, char(c)), {0, 0, 0, 255});
    EXPECT_NE(image.rgba, blank.rgba) << "'" << char(c) << "' draws nothing";
    if (c != '?') {
      EXPECT_NE(image.rgba, question.rgba) << "'" << char(c) << "' has no glyph";
    }
  }
}

}  // namespace
}  // namespace loopsim::render
