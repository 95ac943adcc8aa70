// build_scene: visuals and link poses into draw items, without GL.
#include <gtest/gtest.h>

#include "dynamics/kinematics.hpp"
#include "render/draw_list.hpp"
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

}  // namespace
}  // namespace loopsim::render
