// The closure spellings of other projects (Gazebo, older URDF+, the urdfdom proposal, a second
// parent joint, the Extended URDF sidecar), the warnings for closures that are not read, the
// repairs of published mass data, and the floating base — each on a small file in that spelling.
#include <gtest/gtest.h>

#include <tuple>

#include <Eigen/Eigenvalues>
#include <fstream>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/mobility.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

using test::parse;

// The crank-rocker of test_urdf_spellings.cpp: the coupler's point (3,3,0) meets the rocker's
// point (0,4,0) at the zero pose, where every link frame has the world's axes.
std::string four_bar(const std::string& closure, const std::string& extra_links = "") {
  return test::robot("  <link name=\"ground\"/>\n" + test::massive_link("crank") + test::massive_link("coupler") +
                     test::massive_link("rocker") + extra_links +
                     "  <joint name=\"j1\" type=\"continuous\"><parent link=\"ground\"/><child link=\"crank\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"j2\" type=\"continuous\"><parent link=\"crank\"/><child link=\"coupler\"/><origin xyz=\"0 1 0\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"j3\" type=\"continuous\"><parent link=\"ground\"/><child link=\"rocker\"/><origin xyz=\"3 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n" +
                     closure);
}

double zero_pose_residual(const Model& m) {
  ConstraintWorkspace ws(m);
  VecX phi;
  evaluate_constraints(m, forward_kinematics(m), ws, phi, nullptr);
  return phi.cwiseAbs().maxCoeff();
}

// One loop from coupler to rocker, closed at the zero pose, with `rows` rows and DOF `dof`.
void expect_four_bar_loop(const std::string& closure, JointType type, const std::string& spelling, int rows, int dof) {
  SCOPED_TRACE(spelling);
  Diagnostics d;
  const RobotSpec spec = parse(four_bar(closure), d);
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().str();
  ASSERT_EQ(spec.loops.size(), 1u);
  const JointSpec& loop = spec.loops[0];
  EXPECT_EQ(loop.type, type);
  EXPECT_EQ(loop.spelling, spelling);
  EXPECT_EQ(loop.parent, "coupler");
  EXPECT_EQ(loop.child, "rocker");
  // The loop frame in the world at the zero pose is (3, 4, 0) from both sides.
  EXPECT_TRUE((Vec3(0, 1, 0) + loop.X_PJ.p).isApprox(Vec3(3, 4, 0)));
  EXPECT_TRUE((Vec3(3, 0, 0) + loop.X_CJ.p).isApprox(Vec3(3, 4, 0)));
  const Model m = build_model(spec, d);
  EXPECT_EQ(m.ncn(), 15 + rows);
  // Coordinates are O(1) m; 1e-14 is ~50 ε.
  EXPECT_LT(zero_pose_residual(m), 1e-14);
  EXPECT_EQ(analyze_mobility(m).dof_rank, dof);
}

// ----- Gazebo ------------------------------------------------------------------------------------

TEST(GazeboClosure, RevolutePoseInTheChildFrame) {
  expect_four_bar_loop(R"(<gazebo>
    <joint name="close" type="revolute">
      <parent>coupler</parent>
      <child>rocker</child>
      <pose>0 4 0 0 0 0</pose>
      <axis><xyz>0 0 1</xyz></axis>
    </joint>
  </gazebo>)", JointType::Revolute, "gazebo joint", 5, 1);
}

TEST(GazeboClosure, FixedWeldsTheCouplerToTheRocker) {
  // A fixed closure makes coupler and rocker one rigid triangle with the crank: no motion left.
  expect_four_bar_loop(R"(<gazebo><joint name="close" type="fixed"><parent>coupler</parent><child>rocker</child>
    <pose>0 4 0 0 0 0</pose></joint></gazebo>)", JointType::Fixed, "gazebo joint", 6, 0);
}

TEST(GazeboClosure, RotatedPoseAndModelFrameAxis) {
  // The joint frame turned 90° about z in the rocker: the parent's frame is turned the same way
  // (both links have the world's axes at zero), and an axis given in the model frame is the
  // world z, which is z of the turned frame too; an axis along world x becomes the frame's -y.
  Diagnostics d;
  const RobotSpec s = parse(four_bar(R"(<gazebo><joint name="close" type="revolute"><parent>coupler</parent><child>rocker</child>
    <pose>0 4 0 0 0 1.5707963267948966</pose><axis><xyz expressed_in="__model__">1 0 0</xyz></axis></joint></gazebo>)"), d);
  ASSERT_EQ(s.loops.size(), 1u);
  EXPECT_TRUE(s.loops[0].X_PJ.R.isApprox(rotation_from_rpy(Vec3(0, 0, M_PI / 2))));
  EXPECT_TRUE(s.loops[0].axis.isApprox(Vec3(0, -1, 0), 1e-12));
}

TEST(GazeboClosure, UnreadTypeIsAWarningNamingIt) {
  Diagnostics d;
  const std::string xml = four_bar(R"(<gazebo>
    <joint name="screwy" type="screw"><parent>coupler</parent><child>rocker</child></joint></gazebo>)");
  const RobotSpec s = parse(xml, d);
  EXPECT_TRUE(s.loops.empty());
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "screwy"));
  EXPECT_NE(d.warnings[0].message.find("'screwy' has type 'screw'"), std::string::npos);
  EXPECT_NE(d.warnings[0].message.find("not read"), std::string::npos);
}

// ----- older URDF+ rolling constraint, urdfdom proposal ----------------------------------------

TEST(RollingConstraint, IsTheCouplingRow) {
  const std::string links = "  <link name=\"base\"/>\n" + test::massive_link("a") + test::massive_link("rotor") +
                            "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n"
                            "  <joint name=\"jr\" type=\"continuous\"><parent link=\"base\"/><child link=\"rotor\"/><origin xyz=\"0 1 0\"/><axis xyz=\"0 0 1\"/></joint>\n";
  Diagnostics d;
  const Model rolling = test::build(test::robot(links + R"(  <constraint name="gear" type="rolling">
    <predecessor link="a"/><successor link="rotor"/><ratio value="6"/></constraint>
)"), d);
  EXPECT_TRUE(d.warnings.empty());
  const Model coupling = test::build(test::robot(links + R"(  <coupling name="gear"><predecessor link="a"/><successor link="rotor"/><ratio value="6"/></coupling>
)"));
  ASSERT_EQ(rolling.couplings.size(), 1u);
  EXPECT_EQ(rolling.couplings[0].spelling, "rolling");
  EXPECT_EQ(rolling.joints[rolling.couplings[0].leader].name, "ja");
  EXPECT_EQ(rolling.joints[rolling.couplings[0].follower].name, "jr");
  EXPECT_DOUBLE_EQ(rolling.couplings[0].ratio, 6.0);
  EXPECT_EQ(rolling.ncn(), coupling.ncn());
  // At ja = 0.2 the rotor is at 1.2: the row vanishes, and not at 1.1.
  ConstraintWorkspace ws(rolling);
  VecX phi;
  evaluate_constraints(rolling, forward_kinematics(rolling, {{"ja", 0.2}, {"jr", 1.2}}), ws, phi, nullptr);
  EXPECT_LT(std::abs(phi(rolling.couplings[0].row)), 1e-14);
  evaluate_constraints(rolling, forward_kinematics(rolling, {{"ja", 0.2}, {"jr", 1.1}}), ws, phi, nullptr);
  EXPECT_GT(std::abs(phi(rolling.couplings[0].row)), 0.05);
}

TEST(UrdfdomConstraint, Revolute) {
  expect_four_bar_loop(R"(<constraint name="close" type="revolute_joint">
    <parent link="coupler"/><parent_origin xyz="3 3 0" rpy="0 0 0"/><parent_axis xyz="0 0 1"/>
    <child link="rocker"/><child_origin xyz="0 4 0" rpy="0 0 0"/>
  </constraint>)", JointType::Revolute, "urdfdom constraint", 5, 1);
}

TEST(UrdfdomConstraint, SphericalAndUniversal) {
  expect_four_bar_loop(R"(<constraint name="close" type="spherical">
    <parent link="coupler"/><parent_origin xyz="3 3 0"/><child link="rocker"/><child_origin xyz="0 4 0"/>
  </constraint>)", JointType::Spherical, "urdfdom constraint", 3, 1);
  // Universal: first axis z in the coupler, second axis x in the rocker; a planar four-bar
  // with a universal closure keeps one DOF (the out-of-plane rotation is the rows' own).
  Diagnostics d;
  const RobotSpec s = parse(four_bar(R"(<constraint name="close" type="universal">
    <parent link="coupler"/><parent_origin xyz="3 3 0"/><parent_axis xyz="0 0 1"/>
    <child link="rocker"/><child_origin xyz="0 4 0"/><child_axis xyz="1 0 0"/></constraint>)"), d);
  ASSERT_EQ(s.loops.size(), 1u);
  EXPECT_EQ(s.loops[0].type, JointType::Universal);
  ASSERT_TRUE(s.loops[0].axis2.has_value());
  EXPECT_TRUE(s.loops[0].axis2->isApprox(Vec3::UnitX()));
  EXPECT_EQ(build_model(s, d).ncn(), 15 + 4);
}

TEST(UrdfdomConstraint, LinkTypeIsAWarningNotAGuess) {
  Diagnostics d;
  const RobotSpec s = parse(four_bar(R"(<constraint name="rod" type="link"><parent link="coupler"/><child link="rocker"/></constraint>)"), d);
  EXPECT_TRUE(s.loops.empty());
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].message.find("'rod' has type 'link'"), std::string::npos);
}

// ----- a link that is the child of two joints ----------------------------------------------------

TEST(SecondParent, TheLaterJointIsReadAsALoopWithAWarning) {
  Diagnostics d;
  // The rocker's tip (a link welded to the rocker at (0,4,0)) is also the child of a revolute on
  // the coupler at (3,3,0): the file's way of closing the loop there.
  const std::string xml = four_bar(
      "  <joint name=\"tip\" type=\"fixed\"><parent link=\"rocker\"/><child link=\"rocker_tip\"/><origin xyz=\"0 4 0\"/></joint>\n"
      "  <joint name=\"close\" type=\"continuous\"><parent link=\"coupler\"/><child link=\"rocker_tip\"/><origin xyz=\"3 3 0\"/><axis xyz=\"0 0 1\"/></joint>\n",
      "  <link name=\"rocker_tip\"/>\n");
  const RobotSpec s = parse(xml, d);
  EXPECT_EQ(s.joints.size(), 4u);  // urdfdom saw the tree without it
  ASSERT_EQ(s.loops.size(), 1u);
  EXPECT_EQ(s.loops[0].spelling, "second parent joint");
  EXPECT_EQ(s.loops[0].parent, "coupler");
  EXPECT_EQ(s.loops[0].child, "rocker_tip");
  EXPECT_TRUE(s.loops[0].X_PJ.p.isApprox(Vec3(3, 3, 0)));
  EXPECT_TRUE(s.loops[0].X_CJ.p.isZero());
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "name=\"close\""));
  EXPECT_NE(d.warnings[0].message.find("link 'rocker_tip' is the child of two joints, 'tip'"), std::string::npos);
  const Model m = build_model(s, d);
  EXPECT_EQ(m.ncn(), 20);
  EXPECT_LT(zero_pose_residual(m), 1e-14);
  EXPECT_EQ(analyze_mobility(m).dof_rank, 1);
}

// ----- transmissions -----------------------------------------------------------------------------

TEST(Transmission, CouplingSeveralJointsIsAWarning) {
  Diagnostics d;
  const std::string xml = four_bar(R"(<transmission name="diff"><type>transmission_interface/DifferentialTransmission</type>
    <joint name="j1"><role>joint1</role></joint><joint name="j3"><role>joint2</role></joint>
    <actuator name="m1"/><actuator name="m2"/></transmission>
  <transmission name="simple"><type>transmission_interface/SimpleTransmission</type><joint name="j2"/><actuator name="m3"/></transmission>)");
  parse(xml, d);
  ASSERT_EQ(d.warnings.size(), 1u);  // the single-joint transmission couples nothing
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "name=\"diff\""));
  EXPECT_NE(d.warnings[0].message.find("couples joints 'j1' and 'j3'"), std::string::npos);
}

// ----- the Extended URDF sidecar -------------------------------------------------------------

struct SidecarFiles {
  std::filesystem::path dir, urdf, yaml;
};

// robot.urdf: the four-bar open, with frame links A on the coupler at (3,3,0) and B on the rocker
// at (0,4,0) (the Extended URDF convention: frames are fixed child links).
SidecarFiles sidecar_files(const std::string& name, const std::string& yaml, const std::string& yaml_name = "robot.yaml") {
  SidecarFiles f;
  f.dir = test::fresh_dir(name);
  std::filesystem::create_directories(f.dir);
  f.urdf = f.dir / "robot.urdf";
  f.yaml = f.dir / yaml_name;
  std::ofstream(f.urdf) << four_bar(
      "  <joint name=\"fa\" type=\"fixed\"><parent link=\"coupler\"/><child link=\"closedloop_A\"/><origin xyz=\"3 3 0\"/></joint>\n"
      "  <joint name=\"fb\" type=\"fixed\"><parent link=\"rocker\"/><child link=\"closedloop_B\"/><origin xyz=\"0 4 0\"/></joint>\n",
      "  <link name=\"closedloop_A\"/>\n  <link name=\"closedloop_B\"/>\n");
  std::ofstream(f.yaml) << yaml;
  return f;
}

TEST(LoopSidecar, ThreeDPairIsASphericalLoop) {
  const auto f = sidecar_files("sidecar3d", "closed_loop: [['closedloop_A', 'closedloop_B']]\ntype: ['3d']\nname_mot: ['j1']\n");
  // Not given: a warning naming the file, and the open tree's DOF (three).
  Diagnostics open;
  const Model m_open = load_model(f.urdf.string(), {}, open);
  ASSERT_EQ(open.warnings.size(), 1u);
  EXPECT_EQ(open.warnings[0].where.file, f.yaml.string());
  EXPECT_EQ(open.warnings[0].where.line, 1);
  EXPECT_NE(open.warnings[0].message.find("has closed_loop keys"), std::string::npos);
  EXPECT_EQ(analyze_mobility(m_open).dof_rank, 3);
  // Given: the loop, no warning, DOF one.
  Diagnostics d;
  UrdfOptions o;
  o.loops_file = f.yaml.string();
  const Model m = load_model(f.urdf.string(), o, d);
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().str();
  int loops = 0;
  for (const Joint& j : m.joints)
    if (j.is_loop) {
      ++loops;
      EXPECT_EQ(j.spelling, "Extended URDF sidecar");
      EXPECT_EQ(j.type, JointType::Spherical);
      EXPECT_EQ(j.name, "closedloop_A_to_closedloop_B");
      EXPECT_EQ(j.where.file, f.yaml.string());
    }
  EXPECT_EQ(loops, 1);
  EXPECT_LT(zero_pose_residual(m), 1e-14);
  EXPECT_EQ(analyze_mobility(m).dof_rank, 1);
  std::filesystem::remove_all(f.dir);
}

TEST(LoopSidecar, SixDPairIsAFixedLoopAndJointTypesAreReplaced) {
  const auto f = sidecar_files("sidecar6d", "{\"closed_loop\": [[\"closedloop_A\", \"closedloop_B\"]], \"type\": [\"6D\"], "
                                            "\"joint_name\": [\"j2\"], \"joint_type\": [\"SPHERICAL\"]}\n", "robot.json");
  Diagnostics d;
  UrdfOptions o;
  o.loops_file = f.yaml.string();
  const Model m = load_model(f.urdf.string(), o, d);
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().str();
  EXPECT_EQ(m.joints.back().type, JointType::Fixed);
  EXPECT_EQ(m.tree_joints[m.find_tree_joint("j2")].type, JointType::Spherical);
  // 3 bodies; rows: j1, j3 revolute 5 each, j2 spherical 3, the weld 6.
  EXPECT_EQ(m.ncn(), 5 + 5 + 3 + 6);
  std::filesystem::remove_all(f.dir);
}

TEST(LoopSidecar, BadSidecarsAreOneLineErrorsAtTheirLine) {
  struct Case {
    std::string yaml, message;
    int line;
  };
  const std::vector<Case> cases = {
      {"closed_loop: [['closedloop_A', 'closedloop_B']]\ntype: ['3d', '6d']\n", "type has 2 entries for 1 closed_loop pairs", 2},
      {"closed_loop:\n  - ['closedloop_A', 'nowhere']\ntype: ['3d']\n", "closed_loop names 'nowhere', which is no link or joint", 2},
      {"closed_loop: [['closedloop_A', 'closedloop_B']]\ntype:\n  - 4d\n", "closed_loop type '4d' is neither 6d", 3},
      {"closed_loop: [['closedloop_A', 'closedloop_B']]\n", "needs a 'type' list", 1},
      {"closed_loop: [['closedloop_A']]\ntype: ['3d']\n", "must be a pair of frame names", 1},
      {"closed_loop: [[\n", "YAML syntax", 2},
      {"joint_name: ['j2']\njoint_type: ['HELICAL']\n", "joint_type 'HELICAL' is not read", 2},
      {"model: robot.urdf\nduration: 1\n", "the loop sidecar has no 'closed_loop' (or 'joint_name') key: it is a scene", 1},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.yaml);
    const auto f = sidecar_files("sidecar_bad", c.yaml);
    Diagnostics d;
    UrdfOptions o;
    o.loops_file = f.yaml.string();
    try {
      load_model(f.urdf.string(), o, d);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().file, f.yaml.string());
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
    std::filesystem::remove_all(f.dir);
  }
}

// An unknown motor name and an unknown key are one warning each, at their line.
TEST(LoopSidecar, UnknownMotorOrKeyIsAWarning) {
  const std::string loop = "closed_loop: [['closedloop_A', 'closedloop_B']]\ntype: ['3d']\n";
  for (const auto& [name, extra, message] :
       {std::tuple{"sidecar_mot", "name_mot: ['j1', 'motor_x']\n", "name_mot names 'motor_x'"},
        std::tuple{"sidecar_key", "closed_loops_extra: 1\n", "unknown key 'closed_loops_extra' in the loop sidecar is ignored"}}) {
    const auto f = sidecar_files(name, loop + extra);
    Diagnostics d;
    UrdfOptions o;
    o.loops_file = f.yaml.string();
    load_model(f.urdf.string(), o, d);
    ASSERT_EQ(d.warnings.size(), 1u) << name;
    EXPECT_EQ(d.warnings[0].where.line, 3) << name;
    EXPECT_NE(d.warnings[0].message.find(message), std::string::npos) << d.warnings[0].message;
    std::filesystem::remove_all(f.dir);
  }
}

TEST(LoopSidecar, FileWithTheStemWarnsButASceneDoesNot) {
  {
    const auto f = sidecar_files("sidecar_stem", "loops: something\n");
    Diagnostics d;
    load_model(f.urdf.string(), {}, d);
    ASSERT_EQ(d.warnings.size(), 1u);
    EXPECT_NE(d.warnings[0].message.find("has the URDF's stem and was not read"), std::string::npos);
    std::filesystem::remove_all(f.dir);
  }
  {
    // Another name, but a closed_loop key: warned too; an unrelated YAML is not.
    const auto f = sidecar_files("sidecar_other", "closed_loop: [['closedloop_A', 'closedloop_B']]\ntype: ['3d']\n", "loops_v2.yaml");
    std::ofstream(f.dir / "results.yaml") << "rows: [1, 2, 3]\n";
    Diagnostics d;
    load_model(f.urdf.string(), {}, d);
    ASSERT_EQ(d.warnings.size(), 1u);
    EXPECT_EQ(d.warnings[0].where.file, f.yaml.string());
    std::filesystem::remove_all(f.dir);
  }
  {
    const auto f = sidecar_files("sidecar_scene", "model: robot.urdf\nduration: 1\n");
    Diagnostics d;
    load_model(f.urdf.string(), {}, d);
    EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().str();
    std::filesystem::remove_all(f.dir);
  }
}

// ----- repairs of published mass data ------------------------------------------------------------

std::string link_with_inertia(const std::string& name, const std::string& mass, const std::string& diag) {
  std::istringstream s(diag);
  std::string a, b, c;
  s >> a >> b >> c;
  return "  <link name=\"" + name + "\"><inertial><mass value=\"" + mass + "\"/><inertia ixx=\"" + a + "\" ixy=\"0\" ixz=\"0\" iyy=\"" + b +
         "\" iyz=\"0\" izz=\"" + c + "\"/></inertial></link>\n";
}

TEST(Repairs, TriangleInequalityIsRepairedForEveryLink) {
  const std::string xml = test::robot("  <link name=\"base\"/>\n" + link_with_inertia("a", "1", "1 1 2.08") +
                                      link_with_inertia("b", "1", "0.5 2 1") +
                                      "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/></joint>\n"
                                      "  <joint name=\"jb\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>\n");
  Diagnostics d;
  const Model m = test::build(xml, d);
  ASSERT_EQ(d.warnings.size(), 2u);  // both links, not only the first
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "izz=\"2.08\""));
  EXPECT_NE(d.warnings[0].message.find("link 'a' has an inertia that violates the triangle inequality"), std::string::npos);
  EXPECT_NE(d.warnings[0].message.find("repaired to 1.04, 1.04, 2.08"), std::string::npos);
  EXPECT_NE(d.warnings[1].message.find("link 'b'"), std::string::npos);
  // The repaired moments: the two smaller raised by half the deficit, J1 + J2 = J3 exactly (to
  // rounding of the eigen-decomposition, ~1e-15 relative).
  Eigen::SelfAdjointEigenSolver<Mat3> a(m.bodies[0].inertia), b(m.bodies[1].inertia);
  EXPECT_NEAR(a.eigenvalues()(0), 1.04, 1e-12);
  EXPECT_NEAR(a.eigenvalues()(2), 2.08, 1e-12);
  EXPECT_NEAR(b.eigenvalues()(0), 0.75, 1e-12);
  EXPECT_NEAR(b.eigenvalues()(1), 1.25, 1e-12);
  EXPECT_NEAR(b.eigenvalues()(2), 2.0, 1e-12);
}

TEST(Repairs, MasslessMovingLinksGetTheFloorEach) {
  // A ball joint written as three revolutes through two massless links (the Cassie-like leg).
  const std::string xml = test::robot("  <link name=\"base\"/>\n  <link name=\"rx\"/>\n  <link name=\"ry\"/>\n" +
                                      link_with_inertia("foot", "2", "0.1 0.1 0.1") +
                                      "  <joint name=\"jx\" type=\"continuous\"><parent link=\"base\"/><child link=\"rx\"/><axis xyz=\"1 0 0\"/></joint>\n"
                                      "  <joint name=\"jy\" type=\"continuous\"><parent link=\"rx\"/><child link=\"ry\"/><axis xyz=\"0 1 0\"/></joint>\n"
                                      "  <joint name=\"jz\" type=\"continuous\"><parent link=\"ry\"/><child link=\"foot\"/><axis xyz=\"0 0 1\"/></joint>\n");
  Diagnostics d;
  const Model m = test::build(xml, d);
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "<link name=\"rx\"/>"));
  EXPECT_NE(d.warnings[0].message.find("link 'rx' moves (joint 'jx') but has zero mass: given 0.002 kg"), std::string::npos);
  EXPECT_NE(d.warnings[1].message.find("link 'ry'"), std::string::npos);
  EXPECT_DOUBLE_EQ(m.bodies[m.find_body("rx")].mass, 2e-3);
  EXPECT_TRUE(m.bodies[m.find_body("ry")].inertia.isApprox(0.4 * 2e-3 * 1e-4 * Mat3::Identity()));
  EXPECT_EQ(analyze_mobility(m).dof_rank, 3);
}

// ----- missing meshes ----------------------------------------------------------------------------

TEST(MissingMesh, IsAWarningUnlessTheMeshesAreNeeded) {
  const std::string xml = test::robot("  <link name=\"base\">\n<visual><geometry>\n<mesh filename=\"meshes/nothing.stl\"/></geometry></visual></link>\n");
  Diagnostics d;
  const RobotSpec s = parse(xml, d);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(xml, "nothing.stl"));
  EXPECT_NE(d.warnings[0].message.find("mesh file 'meshes/nothing.stl' does not exist"), std::string::npos);
  EXPECT_TRUE(s.links[0].visuals[0].geometry.mesh_path.empty());
  UrdfOptions o;
  o.missing_mesh_is_error = true;
  Diagnostics d2;
  EXPECT_THROW(parse(xml, d2, o), InputError);
}

// ----- the base ----------------------------------------------------------------------------------

TEST(FloatingBase, FreesTheRootLinkWithSixCoordinates) {
  const auto dir = test::fresh_dir("floating");
  std::filesystem::create_directories(dir);
  const auto path = dir / "arm.urdf";
  std::ofstream(path) << test::robot(test::massive_link("base") + test::massive_link("a") +
                                     "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n");
  Diagnostics d;
  const Model fixed = load_model(path.string(), {}, d);
  UrdfOptions o;
  o.base = BaseMode::Floating;
  const Model floating = load_model(path.string(), o, d);
  EXPECT_TRUE(d.warnings.empty());
  EXPECT_EQ(fixed.nb(), 1);
  EXPECT_EQ(floating.nb(), 2);
  EXPECT_EQ(analyze_mobility(fixed).dof_rank, 1);
  EXPECT_EQ(analyze_mobility(floating).dof_rank, 7);
  EXPECT_EQ(floating.links[floating.root_link].name, "world");
  // A root called 'world' is the world: it stays fixed, and the report says so.
  std::ofstream(path) << test::robot("  <link name=\"world\"/>\n" + test::massive_link("a") +
                                     "  <joint name=\"ja\" type=\"continuous\"><parent link=\"world\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n");
  Diagnostics dw;
  const Model world = load_model(path.string(), o, dw);
  EXPECT_EQ(world.nb(), 1);
  ASSERT_EQ(dw.warnings.size(), 1u);
  EXPECT_EQ(dw.warnings[0].where.line, 3);
  EXPECT_NE(dw.warnings[0].message.find("the root link is called 'world', the world itself: the base stays fixed"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
