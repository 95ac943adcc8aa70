// Links welded by fixed joints become one body whose mass properties are combined exactly.
#include <gtest/gtest.h>

#include "dynamics/kinematics.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

TEST(CombineMassProperties, TwoPointMassesOnARod) {
  // 1 kg at x = 0 and 3 kg at x = 2: COM at x = 1.5; J_yy = J_zz = 1·1.5² + 3·0.5² = 3.
  const auto mp = combine_mass_properties({{1.0, Vec3(0, 0, 0), Mat3::Identity(), Mat3::Zero()},
                                           {3.0, Vec3(2, 0, 0), Mat3::Identity(), Mat3::Zero()}});
  EXPECT_DOUBLE_EQ(mp.mass, 4.0);
  EXPECT_TRUE(mp.com.isApprox(Vec3(1.5, 0, 0)));
  EXPECT_NEAR(mp.inertia(0, 0), 0.0, 1e-15);
  EXPECT_NEAR(mp.inertia(1, 1), 3.0, 1e-14);
  EXPECT_NEAR(mp.inertia(2, 2), 3.0, 1e-14);
}

TEST(CombineMassProperties, RotatedPartInertia) {
  // A part whose inertia frame is turned 90° about z: its Jxx and Jyy swap.
  const Mat3 Rz = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
  const auto mp = combine_mass_properties({{2.0, Vec3::Zero(), Rz, Vec3(1, 2, 3).asDiagonal()}});
  EXPECT_NEAR(mp.inertia(0, 0), 2.0, 1e-14);
  EXPECT_NEAR(mp.inertia(1, 1), 1.0, 1e-14);
  EXPECT_NEAR(mp.inertia(2, 2), 3.0, 1e-14);
}

// base --revolute--> arm --fixed (origin 1 0 0, rpy 0 0 90°)--> tool
//   arm:  2 kg, COM (0.5, 0, 0), J = diag(0.01, 0.2, 0.2)
//   tool: 1 kg, COM (0, 0.2, 0) in the tool frame = (0.8, 0, 0) in the arm frame... (rotated +90°
//         about z: tool y maps to arm −x), J_tool = diag(0.001, 0.002, 0.003) in the tool frame.
// Hand calculation in the arm frame:
//   m = 3, c = (2·0.5 + 1·0.8)/3 = 0.6 on x.
//   arm about c:  diag(0.01, 0.2 + 2·0.1², 0.2 + 2·0.1²) = diag(0.01, 0.22, 0.22)
//   tool about c: R J Rᵀ = diag(0.002, 0.001, 0.003), plus 1·0.2² on y and z: diag(0.002, 0.041, 0.043)
//   total:        diag(0.012, 0.261, 0.263)
const char* kWelded = R"(<?xml version="1.0"?>
<robot name="welded">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0.2 0"/><mass value="1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <link name="flange"/>
  <link name="plate"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <joint name="weld" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="to_flange" type="fixed"><parent link="base"/><child link="flange"/><origin xyz="0 0 -1"/></joint>
  <joint name="to_plate" type="fixed"><parent link="flange"/><child link="plate"/></joint>
</robot>
)";

TEST(Merge, FixedLinksBecomeOneBodyWithCombinedMassProperties) {
  const Model m = test::build(kWelded);
  ASSERT_EQ(m.nb(), 1);
  const Body& b = m.bodies[0];
  EXPECT_EQ(b.name, "arm");
  EXPECT_DOUBLE_EQ(b.mass, 3.0);
  // Body axes are the arm's link axes (two massive parts); tolerance: the inputs are exact to
  // ~1e-16 and the sums involve a handful of operations.
  const Mat3 expected = Vec3(0.012, 0.261, 0.263).asDiagonal();
  EXPECT_LT((b.inertia - expected).cwiseAbs().maxCoeff(), 1e-14) << b.inertia;
  // The arm's link frame sits 0.6 m behind the COM.
  const Link& arm = m.links[m.find_link("arm")];
  EXPECT_TRUE(arm.X_BL.p.isApprox(Vec3(-0.6, 0, 0)));
  EXPECT_EQ(m.links[m.find_link("tool")].body, 0);
  EXPECT_EQ(m.merged.size(), 3u);
  EXPECT_EQ(m.ncn(), 5);  // only the shoulder
}

TEST(Merge, LinksWeldedToTheRootAreGround) {
  const Model m = test::build(kWelded);
  for (const char* name : {"base", "flange", "plate"}) {
    const Link& l = m.links[m.find_link(name)];
    EXPECT_EQ(l.body, kGround) << name;
  }
  EXPECT_TRUE(m.links[m.find_link("plate")].X_BL.p.isApprox(Vec3(0, 0, -1)));
}

TEST(Merge, LinkPosesFromBodyCoordinatesMatchTheTree) {
  const Model m = test::build(kWelded);
  const VecX q = forward_kinematics(m, {{"shoulder", 0.3}});
  const auto X = link_poses(m, q);
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  const Transform& tool = X[m.find_link("tool")];
  EXPECT_TRUE(tool.p.isApprox(R * Vec3(1, 0, 0)));
  EXPECT_TRUE(tool.R.isApprox(R * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix()));
  // The body's COM in the world: 0.6 m along the rotated arm.
  EXPECT_TRUE(body_position(q, 0).isApprox(R * Vec3(0.6, 0, 0)));
}

TEST(Merge, SingleMassiveLinkKeepsItsInertialFrameAxes) {
  const Model m = test::build(test::robot(R"(  <link name="base"/>
  <link name="a"><inertial><origin xyz="0 0 1" rpy="0 0 0.5"/><mass value="2"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link>
  <joint name="j" type="floating"><parent link="base"/><child link="a"/></joint>
)"));
  ASSERT_EQ(m.nb(), 1);
  EXPECT_TRUE(m.bodies[0].inertia.isApprox(Mat3(Vec3(1, 2, 3).asDiagonal())));
  const Transform& X_BL = m.links[m.find_link("a")].X_BL;
  EXPECT_TRUE((X_BL * Vec3(0, 0, 1)).isZero(1e-15));  // link point at the COM maps to the origin
  EXPECT_TRUE(X_BL.R.isApprox(Eigen::AngleAxisd(-0.5, Vec3::UnitZ()).toRotationMatrix()));
  EXPECT_EQ(m.ncn(), 0);
}

}  // namespace
}  // namespace loopsim
