// Every loop-closure spelling that real files use is read into the same record.
#include <gtest/gtest.h>

#include <fstream>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

using test::build;
using test::parse;

// The example crank-rocker (models/examples/four_bar.urdf, geometry there) without its loop: the
// coupler's point (3,3,0) meets the rocker's point (0,4,0) at the zero pose.
std::string four_bar(const std::string& closure) {
  return test::robot("  <link name=\"ground\"/>\n" + test::massive_link("crank") + test::massive_link("coupler") +
                     test::massive_link("rocker") +
                     "  <joint name=\"j1\" type=\"continuous\"><parent link=\"ground\"/><child link=\"crank\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"j2\" type=\"continuous\"><parent link=\"crank\"/><child link=\"coupler\"/><origin xyz=\"0 1 0\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"j3\" type=\"continuous\"><parent link=\"ground\"/><child link=\"rocker\"/><origin xyz=\"3 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n" +
                     closure);
}

void expect_closure(const std::string& closure, JointType type, const std::string& spelling, int rows) {
  SCOPED_TRACE(spelling);
  Diagnostics d;
  const RobotSpec spec = parse(four_bar(closure), d);
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().str();
  ASSERT_EQ(spec.loops.size(), 1u);
  const JointSpec& loop = spec.loops[0];
  EXPECT_EQ(loop.type, type);
  EXPECT_EQ(loop.spelling, spelling);
  EXPECT_TRUE(loop.is_loop);
  EXPECT_EQ(loop.parent, "coupler");
  EXPECT_EQ(loop.child, "rocker");
  EXPECT_TRUE(loop.X_PJ.p.isApprox(Vec3(3, 3, 0)));
  EXPECT_TRUE(loop.X_CJ.p.isApprox(Vec3(0, 4, 0)));
  EXPECT_TRUE(loop.X_PJ.R.isIdentity());
  const Model m = build_model(spec, d);
  EXPECT_EQ(m.ncn(), 15 + rows);
  // The zero pose is closed: Φ vanishes to rounding (coordinates are O(1) m; 1e-14 is ~50 ε).
  ConstraintWorkspace ws(m);
  VecX phi;
  evaluate_constraints(m, forward_kinematics(m), ws, phi, nullptr);
  EXPECT_LT(phi.cwiseAbs().maxCoeff(), 1e-14);
}

// urdfdom reads with tinyxml (version 1), this reader with tinyxml2: a name with a non-ASCII
// character reference or a bare '&' was decoded differently by the two (&#233; as one Latin-1
// byte), urdfdom returned no joint of the name this reader knew, and the next line crashed
// (fuzz_urdf). Both now see one text: the name is the one tinyxml2 decodes, in UTF-8.
// Drake's four-bar (../shared/external-urdf/drake_four_bar_loop_joint.urdf) gives its visuals a
// <material> without a name; urdfdom drops such a <visual> with only a console message, and the
// frames were empty. The link's line gets a warning naming how many visuals were lost; a named
// material is read as before.
TEST(UrdfSpellings, AVisualUrdfdomDropsIsAWarningAtItsLink) {
  const auto link = [](const std::string& visual) {
    return "  <link name=\"arm\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" "
           "iyz=\"0\" izz=\"1\"/></inertial>\n    <visual><geometry><box size=\"1 1 1\"/></geometry></visual>\n    " +
           visual + "</link>\n";
  };
  Diagnostics lost;
  const std::string xml = test::robot(link("<visual><geometry></geometry></visual>"));
  const RobotSpec a = parse(xml, lost);
  ASSERT_EQ(lost.warnings.size(), 1u);
  EXPECT_EQ(lost.warnings[0].where.line, test::line_of(xml, "<link name=\"arm\""));
  EXPECT_NE(lost.warnings[0].str().find("link 'arm': 1 of 2 <visual> elements were not read"), std::string::npos)
      << lost.warnings[0].str();
  EXPECT_EQ(a.links[0].visuals.size(), 1u);
}

// Drake's four-bar (and other Drake files) give a <visual> a <material> with a color and no name.
// The URDF spec asks for a name and urdfdom drops the whole <visual> without one; loopsim reads the
// color as Drake does, with a warning at the material.
TEST(UrdfSpellings, AnUnnamedMaterialIsReadWithItsColorAndAWarning) {
  const std::string xml = test::robot(
      "  <link name=\"arm\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" "
      "iyz=\"0\" izz=\"1\"/></inertial>\n    <visual><geometry><box size=\"1 1 1\"/></geometry>\n"
      "    <material><color rgba=\"1 0 0 1\"/></material></visual></link>\n");
  Diagnostics d;
  const RobotSpec spec = parse(xml, d);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "<material>"));
  EXPECT_NE(d.warnings[0].message.find("a <material> without a name"), std::string::npos) << d.warnings[0].str();
  ASSERT_EQ(spec.links[0].visuals.size(), 1u);
  const VisualSpec& v = spec.links[0].visuals[0];
  EXPECT_TRUE(v.material.has_color);
  EXPECT_EQ(v.material.rgba[0], 1.0);
  EXPECT_EQ(v.material.rgba[1], 0.0);
  EXPECT_TRUE(v.material.name.empty());
  Diagnostics named;
  parse(test::robot("  <link name=\"arm\"><visual><geometry><box size=\"1 1 1\"/></geometry><material name=\"red\">"
                    "<color rgba=\"1 0 0 1\"/></material></visual></link>\n"),
        named);
  EXPECT_TRUE(named.warnings.empty()) << named.warnings.front().str();
}

TEST(UrdfSpellings, NamesWithCharacterReferencesReadTheSameThroughBothXmlReaders) {
  const std::vector<std::pair<std::string, std::string>> names{
      {"j&#233;", "j\xc3\xa9"}, {"j&#xe9;x", "j\xc3\xa9x"}, {"j&x", "j&x"}, {"j&amp;x", "j&x"}, {"j&lt;x&gt;", "j<x>"}};
  for (const auto& [written, read] : names) {
    SCOPED_TRACE(written);
    Diagnostics d;
    const RobotSpec spec = parse(test::robot("  <link name=\"base\"/>\n" + test::massive_link("a&#233;") +
                                             "  <joint name=\"" + written + "\" type=\"continuous\"><parent link=\"base\"/>"
                                             "<child link=\"a&#233;\"/><axis xyz=\"0 0 1\"/></joint>\n"),
                                 d);
    ASSERT_EQ(spec.joints.size(), 1u);
    EXPECT_EQ(spec.joints[0].name, read);
    EXPECT_EQ(spec.joints[0].child, "a\xc3\xa9");
    EXPECT_EQ(build_model(spec, d).nb(), 1);
  }
}

TEST(UrdfSpellings, CanonicalLoop) {
  expect_closure(R"(<loop name="close" type="revolute">
    <predecessor link="coupler"><origin xyz="3 3 0" rpy="0 0 0"/></predecessor>
    <successor link="rocker"><origin xyz="0 4 0"/></successor>
    <axis xyz="0 0 1"/>
  </loop>)", JointType::Revolute, "loop", 5);
}

TEST(UrdfSpellings, BallIsAnAliasOfSpherical) {
  expect_closure(R"(<loop name="close" type="ball">
    <predecessor link="coupler"><origin xyz="3 3 0"/></predecessor>
    <successor link="rocker"><origin xyz="0 4 0"/></successor>
  </loop>)", JointType::Spherical, "loop", 3);
}

TEST(UrdfSpellings, LoopJointAttributeForm) {
  expect_closure(R"(<loop_joint name="close" type="revolute">
    <axis xyz="0 0 1"/>
    <link1 link="coupler" xyz="3 3 0" rpy="0 0 0"/>
    <link2 link="rocker" xyz="0 4 0" rpy="0 0 0"/>
  </loop_joint>)", JointType::Revolute, "loop_joint", 5);
}

TEST(UrdfSpellings, LoopJointNestedOrigin) {
  expect_closure(R"(<loop_joint name="close" type="continuous">
    <axis xyz="0 0 1"/>
    <link1 link="coupler"><origin rpy="0 0 0" xyz="3 3 0"/></link1>
    <link2 link="rocker"><origin rpy="0 0 0" xyz="0 4 0"/></link2>
  </loop_joint>)", JointType::Continuous, "loop_joint", 5);
}

TEST(UrdfSpellings, ConstraintTypePositionIsPointCoincidence) {
  expect_closure(R"(<constraint name="close" type="position">
    <predecessor link="coupler"><origin xyz="3 3 0"/></predecessor>
    <successor link="rocker"><origin xyz="0 4 0"/></successor>
  </constraint>)", JointType::Spherical, "constraint", 3);
}

TEST(UrdfSpellings, LoopConstraintParentChildOrigins) {
  expect_closure(R"(<loop_constraint name="close">
    <parent link="coupler"/>
    <child link="rocker"/>
    <parent_origin xyz="3 3 0" rpy="0 0 0"/>
    <child_origin xyz="0 4 0"/>
  </loop_constraint>)", JointType::Spherical, "loop_constraint", 3);
}

TEST(UrdfSpellings, DrakeBallConstraint) {
  expect_closure(R"(<drake:ball_constraint>
    <drake:ball_constraint_body_A name="coupler"/>
    <drake:ball_constraint_body_B name="rocker"/>
    <drake:ball_constraint_p_AP value="3 3 0"/>
    <drake:ball_constraint_p_BQ value="0 4 0"/>
  </drake:ball_constraint>)", JointType::Spherical, "drake:ball_constraint", 3);
}

TEST(UrdfSpellings, UniversalAndDistanceExtensions) {
  Diagnostics d;
  const RobotSpec s = parse(four_bar(R"(<loop name="u" type="universal">
    <predecessor link="coupler"><origin xyz="3 3 0"/></predecessor>
    <successor link="rocker"><origin xyz="0 4 0"/></successor>
    <axis xyz="0 0 1"/><axis2 xyz="1 0 0"/>
  </loop>
  <loop name="d" type="distance">
    <predecessor link="crank"/><successor link="rocker"><origin xyz="0 2 0"/></successor>
    <length value="3.25"/>
  </loop>)"), d);
  ASSERT_EQ(s.loops.size(), 2u);
  EXPECT_EQ(s.loops[0].type, JointType::Universal);
  ASSERT_TRUE(s.loops[0].axis2.has_value());
  EXPECT_TRUE(s.loops[0].axis2->isApprox(Vec3::UnitX()));
  EXPECT_EQ(s.loops[1].type, JointType::Distance);
  EXPECT_DOUBLE_EQ(s.loops[1].length, 3.25);
  EXPECT_EQ(build_model(s, d).ncn(), 15 + 4 + 1);
}

TEST(UrdfSpellings, MimicAndCouplingAreOneRowEach) {
  Diagnostics d;
  const std::string xml = test::robot(
      "  <link name=\"base\"/>\n" + test::massive_link("a") + test::massive_link("b") + test::massive_link("rotor") +
      R"(  <joint name="ja" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jb" type="revolute"><parent link="base"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="ja" multiplier="-1" offset="0.1"/></joint>
  <joint name="jr" type="continuous"><parent link="base"/><child link="rotor"/><origin xyz="0 1 0"/><axis xyz="0 0 1"/></joint>
  <coupling name="gear"><predecessor link="a"/><successor link="rotor"/><ratio value="6"/></coupling>
)");
  const RobotSpec s = parse(xml, d);
  ASSERT_EQ(s.couplings.size(), 2u);
  EXPECT_EQ(s.couplings[0].spelling, "mimic");
  EXPECT_EQ(s.couplings[0].leader_joint, "ja");
  EXPECT_EQ(s.couplings[0].follower_joint, "jb");
  EXPECT_DOUBLE_EQ(s.couplings[0].ratio, -1.0);
  EXPECT_DOUBLE_EQ(s.couplings[0].offset, 0.1);
  EXPECT_EQ(s.couplings[1].spelling, "coupling");
  EXPECT_EQ(s.couplings[1].leader_link, "a");
  EXPECT_EQ(s.couplings[1].follower_link, "rotor");
  const Model m = build_model(s, d);
  ASSERT_EQ(m.couplings.size(), 2u);
  EXPECT_EQ(m.joints[m.couplings[1].leader].name, "ja");
  EXPECT_EQ(m.joints[m.couplings[1].follower].name, "jr");
  EXPECT_EQ(m.ncn(), 3 * 5 + 2);
  // At ja = 0.2, jb = -0.2 + 0.1, jr = 1.2 both rows vanish.
  ConstraintWorkspace ws(m);
  VecX phi;
  evaluate_constraints(m, forward_kinematics(m, {{"ja", 0.2}, {"jb", -0.1}, {"jr", 1.2}}), ws, phi, nullptr);
  EXPECT_LT(phi.cwiseAbs().maxCoeff(), 1e-14);
}

TEST(UrdfSpellings, GrbdaIndependentAttributeIsRead) {
  Diagnostics d;
  const RobotSpec s = parse(test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") +
                                        "  <joint name=\"j\" type=\"continuous\" independent=\"true\"><parent link=\"base\"/><child link=\"a\"/></joint>\n"),
                            d);
  EXPECT_TRUE(d.warnings.empty());
  ASSERT_TRUE(s.joints[0].independent.has_value());
  EXPECT_TRUE(*s.joints[0].independent);
}

TEST(UrdfSpellings, UnknownElementsAndAttributesWarnOnceWithCount) {
  Diagnostics d;
  const std::string xml = test::robot(
      "  <link name=\"base\"><sensor/></link>\n" + test::massive_link("a") + test::massive_link("b") +
      "  <joint name=\"j1\" type=\"continuous\" colour=\"red\"><parent link=\"base\"/><child link=\"a\"/></joint>\n"
      "  <joint name=\"j2\" type=\"continuous\" colour=\"blue\"><parent link=\"a\"/><child link=\"b\"/></joint>\n"
      "  <gazebo><anything goes=\"here\"/></gazebo>\n");
  parse(xml, d);
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "<sensor/>"));
  EXPECT_NE(d.warnings[0].message.find("unknown element <sensor> in <link>"), std::string::npos);
  EXPECT_EQ(d.warnings[1].where.line, test::line_of(xml, "colour=\"red\""));
  EXPECT_NE(d.warnings[1].message.find("unknown attribute 'colour' on <joint> is ignored (2 times)"), std::string::npos);
}

TEST(UrdfSpellings, StrictTurnsWarningsIntoErrors) {
  const auto path = std::filesystem::temp_directory_path() / "loopsim_strict_test.urdf";
  const std::string xml = test::robot("  <link name=\"base\"><sensor/></link>\n");
  std::ofstream(path) << xml;
  Diagnostics d;
  UrdfOptions o;
  EXPECT_NO_THROW(load_model(path.string(), o, d));
  o.strict = true;
  Diagnostics d2;
  try {
    load_model(path.string(), o, d2);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 3);
    EXPECT_NE(std::string(e.what()).find("unknown element <sensor>"), std::string::npos);
  }
  std::filesystem::remove(path);
}

TEST(UrdfSpellings, VisualsMaterialsAndMeshScale) {
  Diagnostics d;
  const RobotSpec s = parse(test::robot(R"(  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/><geometry><box size="1 2 3"/></geometry><material name="red"/></visual>
    <visual><geometry><cylinder radius="0.5" length="2"/></geometry><material name="m"><color rgba="0 1 0 0.5"/></material></visual>
    <visual><geometry><sphere radius="0.25"/></geometry></visual>
    <visual><geometry><mesh filename="meshes/tetra.stl" scale="2 2 2"/></geometry></visual>
    <collision><geometry><mesh filename="package://testpkg/meshes/tetra.stl"/></geometry></collision>
  </link>
)"), d, [] {
    UrdfOptions o;
    o.package_path = {test::data("packages")};
    return o;
  }());
  const auto& v = s.links[0].visuals;
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].geometry.kind, GeometrySpec::Kind::Box);
  EXPECT_TRUE(v[0].geometry.size.isApprox(Vec3(1, 2, 3)));
  EXPECT_TRUE(v[0].X_LV.p.isApprox(Vec3(0, 0, 1)));
  EXPECT_TRUE((v[0].X_LV.R * Vec3::UnitX()).isApprox(Vec3::UnitY()));
  EXPECT_TRUE(v[0].material.rgba.isApprox(Eigen::Vector4d(1, 0, 0, 1)));
  EXPECT_EQ(v[1].geometry.kind, GeometrySpec::Kind::Cylinder);
  EXPECT_DOUBLE_EQ(v[1].geometry.radius, 0.5);
  EXPECT_TRUE(v[1].material.rgba.isApprox(Eigen::Vector4d(0, 1, 0, 0.5)));
  EXPECT_EQ(v[2].geometry.kind, GeometrySpec::Kind::Sphere);
  EXPECT_FALSE(v[2].material.has_color);
  EXPECT_EQ(v[3].geometry.kind, GeometrySpec::Kind::Mesh);
  EXPECT_TRUE(v[3].geometry.scale.isApprox(Vec3(2, 2, 2)));
  EXPECT_TRUE(std::filesystem::equivalent(v[3].geometry.mesh_path, test::data("meshes/tetra.stl")));
  ASSERT_EQ(s.links[0].collisions.size(), 1u);
  EXPECT_TRUE(std::filesystem::equivalent(s.links[0].collisions[0].geometry.mesh_path,
                                          test::data("packages/testpkg/meshes/tetra.stl")));
}

}  // namespace
}  // namespace loopsim
