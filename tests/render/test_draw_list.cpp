// build_scene: visuals and link poses into draw items, without GL.
#include <gtest/gtest.h>

#include "dynamics/kinematics.hpp"
#include "render/draw_list.hpp"
#include "render/frame_settings.hpp"
#include "test_util.hpp"

namespace loopsim::render {
namespace {

TEST(DrawList, VisualsFollowTheirLinksWithShapeScaleAndColour) {
  Diagnostics d;
  const Model m = load_model(test::models("examples/pendulum.urdf"), {}, d);
  const VecX q = forward_kinematics(m, {{"pivot", M_PI / 2}});  // bob straight down (−z)
  const auto items = build_scene(m, link_poses(m, q));
  ASSERT_EQ(items.size(), 2u);
  const DrawItem& rod = items[0];
  EXPECT_EQ(rod.shape, DrawItem::Shape::Cylinder);
  EXPECT_TRUE(rod.scale.isApprox(Vec3(0.02, 0.02, 1.0)));
  EXPECT_TRUE(rod.X_WG.p.isApprox(Vec3(0, 0, -0.5), 1e-12));
  // The cylinder's axis (its z) lies along the arm, now vertical.
  EXPECT_NEAR(std::abs((rod.X_WG.R * Vec3::UnitZ()).z()), 1.0, 1e-12);
  const DrawItem& bob = items[1];
  EXPECT_EQ(bob.shape, DrawItem::Shape::Sphere);
  EXPECT_TRUE(bob.scale.isApprox(Vec3::Constant(0.1)));
  EXPECT_TRUE(bob.X_WG.p.isApprox(Vec3(0, 0, -1), 1e-12));
  EXPECT_FLOAT_EQ(bob.rgba[0], 0.85f);
  EXPECT_EQ(bob.link, m.find_link("arm"));
}

TEST(DrawList, MeshesKeepTheirResolvedPathAndScale) {
  Diagnostics d;
  const RobotSpec spec = parse_urdf_string(
      test::robot("  <link name=\"base\"><visual><origin xyz=\"1 2 3\"/><geometry><mesh filename=\"meshes/tetra.stl\" scale=\"2 3 4\"/></geometry></visual></link>\n"),
      "t.urdf", LOOPSIM_TEST_DATA, {}, d);
  const Model m = build_model(spec, d);
  const auto items = build_scene(m, link_poses(m, VecX()));
  ASSERT_EQ(items.size(), 1u);
  EXPECT_EQ(items[0].shape, DrawItem::Shape::Mesh);
  EXPECT_TRUE(std::filesystem::equivalent(items[0].mesh_path, test::data("meshes/tetra.stl")));
  EXPECT_TRUE(items[0].scale.isApprox(Vec3(2, 3, 4)));
  EXPECT_TRUE(items[0].X_WG.p.isApprox(Vec3(1, 2, 3)));
}

TEST(DrawList, MissingMeshIsDrawnAsTheCollisionShapeOrAMarker) {
  Diagnostics d;
  const RobotSpec spec = parse_urdf_string(
      test::robot("  <link name=\"base\"><visual><geometry><mesh filename=\"meshes/never.stl\"/></geometry></visual>\n"
                  "    <collision><origin xyz=\"0 0 1\"/><geometry><box size=\"1 2 3\"/></geometry></collision></link>\n"
                  "  <link name=\"tip\"><visual><geometry><mesh filename=\"meshes/never.stl\"/></geometry></visual></link>\n"
                  "  <joint name=\"j\" type=\"fixed\"><parent link=\"base\"/><child link=\"tip\"/></joint>\n"),
      "t.urdf", LOOPSIM_TEST_DATA, {}, d);
  EXPECT_EQ(d.warnings.size(), 2u);
  const Model m = build_model(spec, d);
  const auto items = build_scene(m, link_poses(m, VecX()));
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0].shape, DrawItem::Shape::Box);  // the collision box, where it is
  EXPECT_TRUE(items[0].scale.isApprox(Vec3(1, 2, 3)));
  EXPECT_TRUE(items[0].X_WG.p.isApprox(Vec3(0, 0, 1)));
  EXPECT_EQ(items[1].shape, DrawItem::Shape::Box);  // a marker
  EXPECT_TRUE(items[1].scale.isApprox(Vec3::Constant(0.02)));
}

// The default camera frames the model: every corner of a 0.1 m robot's bounding box is inside
// the view, and the box is not a speck (its bounding sphere fills most of the narrower half-angle).
TEST(DrawList, DefaultCameraFramesTheBoundingBox) {
  for (const double size : {0.1, 10.0}) {
    SCOPED_TRACE(size);
    DrawItem box;
    box.shape = DrawItem::Shape::Box;
    box.scale = Vec3(size, 0.5 * size, 0.3 * size);
    box.X_WG.p = Vec3(1.0, 2.0, 0.5 * size);
    const auto [lo, hi] = bounding_box({box});
    EXPECT_TRUE(lo.isApprox(box.X_WG.p - 0.5 * box.scale));
    EXPECT_TRUE(hi.isApprox(box.X_WG.p + 0.5 * box.scale));
    const double aspect = 640.0 / 480.0;
    const Camera c = frame_box(Camera{}, lo, hi, aspect);
    const Vec3 forward = (c.target - c.eye).normalized();
    const Vec3 right = forward.cross(c.up).normalized(), up = right.cross(forward);
    const double tan_v = std::tan(0.5 * c.fov_deg * M_PI / 180.0), tan_h = aspect * tan_v;
    double widest = 0.0;
    for (int k = 0; k < 8; ++k) {
      const Vec3 p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
      const Vec3 v = p - c.eye;
      const double depth = v.dot(forward);
      ASSERT_GT(depth, c.near_m);
      ASSERT_LT(depth, c.far_m);
      const double x = v.dot(right) / depth / tan_h, y = v.dot(up) / depth / tan_v;  // -1..1 on screen
      EXPECT_LT(std::abs(x), 1.0);
      EXPECT_LT(std::abs(y), 1.0);
      widest = std::max({widest, std::abs(x), std::abs(y)});
    }
    EXPECT_GT(widest, 0.4);  // the old default showed the 0.1 m robot at 0.02 of the screen
  }
}

}  // namespace
}  // namespace loopsim::render
