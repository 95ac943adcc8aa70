// Bad input: one InputError "FILE:LINE: error: ..." naming the element, never a crash.
#include <gtest/gtest.h>

#include <fstream>

#include "test_util.hpp"

namespace loopsim {
namespace {

struct BadCase {
  std::string name;
  std::string xml;
  std::string line_marker;  // text on the line the error must point at
  std::string message;      // expected part of the message
  bool meshes_needed = false;
};

std::string two_links(const std::string& joint_and_more) {
  return test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") + test::massive_link("b") + joint_and_more);
}

const std::string kJointA =
    "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n";
const std::string kJointB =
    "  <joint name=\"jb\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/></joint>\n";

std::vector<BadCase> cases() {
  return {
      {"MalformedXml", "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n  <link name=\"a\">\n</robot>\n", "<link name=\"a\">",
       "malformed XML"},
      {"RootIsNotRobot", "<?xml version=\"1.0\"?>\n<model name=\"t\"/>\n", "<model", "root element must be <robot>"},
      {"UnknownParentLink",
       two_links("  <joint name=\"ja\" type=\"continuous\"><parent link=\"nowhere\"/><child link=\"a\"/></joint>\n" + kJointB),
       "nowhere", "joint 'ja' names unknown parent link 'nowhere'"},
      // urdfdom gives the link itself as its own child: the model it returns owns itself, and
      // was never freed (fuzz_urdf; LeakSanitizer in the sanitizer build checks it at exit).
      {"JointFromALinkToItself",
       two_links(kJointA + "  <joint name=\"jb\" type=\"continuous\"><parent link=\"b\"/><child link=\"b\"/></joint>\n"),
       "name=\"jb\"", "joint 'jb' connects link 'b' to itself"},
      {"UnknownChildLink",
       two_links(kJointA + "  <joint name=\"jb\" type=\"continuous\"><parent link=\"a\"/>\n<child link=\"ghost\"/></joint>\n"),
       "ghost", "joint 'jb' names unknown child link 'ghost'"},
      {"UnknownLinkInLoop",
       two_links(kJointA + kJointB + "  <loop name=\"l\" type=\"spherical\">\n<predecessor link=\"b\"/>\n<successor link=\"knuckle_fl\"/>\n</loop>\n"),
       "knuckle_fl", "loop 'l' <successor> names unknown link 'knuckle_fl'"},
      {"UnknownJointType",
       two_links("  <joint name=\"ja\" type=\"hinge\"><parent link=\"base\"/><child link=\"a\"/></joint>\n" + kJointB), "hinge",
       "joint 'ja' has unknown type 'hinge'"},
      {"ExtensionTypeOnTreeJoint",
       two_links("  <joint name=\"ja\" type=\"spherical\"><parent link=\"base\"/><child link=\"a\"/></joint>\n" + kJointB),
       "spherical", "write it as a <loop type=\"spherical\"> element"},
      {"TwoParentsOneFloating",
       two_links(kJointA + kJointB + "  <joint name=\"jc\" type=\"floating\"><parent link=\"base\"/><child link=\"b\"/></joint>\n"),
       "name=\"jc\"", "link 'b' has two parents: joint 'jb' (line 7) and floating joint 'jc', which constrains nothing"},
      {"RollingWithoutRatio",
       two_links(kJointA + kJointB + "  <constraint name=\"g\" type=\"rolling\"><predecessor link=\"a\"/><successor link=\"b\"/></constraint>\n"),
       "name=\"g\"", "<constraint type=\"rolling\"> 'g' needs a <ratio> element"},
      {"UnknownConstraintType",
       two_links(kJointA + kJointB + "  <constraint name=\"c\" type=\"weld\"><predecessor link=\"b\"/><successor link=\"base\"/></constraint>\n"),
       "name=\"c\"", "<constraint> 'c' has unknown type 'weld' (with <predecessor>/<successor>: type=\"position\""},
      {"UrdfdomConstraintUnknownType",
       two_links(kJointA + kJointB + "  <constraint name=\"c\" type=\"screw_joint\"><parent link=\"b\"/><child link=\"base\"/></constraint>\n"),
       "name=\"c\"", "<constraint> 'c' has unknown type 'screw_joint'"},
      {"UrdfdomUniversalWithoutChildAxis",
       two_links(kJointA + kJointB + "  <constraint name=\"u\" type=\"universal\"><parent link=\"b\"/><parent_axis xyz=\"0 0 1\"/><child link=\"base\"/></constraint>\n"),
       "name=\"u\"", "universal <constraint> 'u' needs a <child_axis> element"},
      {"UrdfdomConstraintUnknownLink",
       two_links(kJointA + kJointB + "  <constraint name=\"c\" type=\"spherical\"><parent link=\"b\"/>\n<child link=\"ghost\"/></constraint>\n"),
       "ghost", "<constraint> 'c' <child> names unknown link 'ghost'"},
      {"GazeboJointUnknownLink",
       two_links(kJointA + kJointB + "  <gazebo><joint name=\"g\" type=\"revolute\"><parent>b</parent>\n<child>ghost</child></joint></gazebo>\n"),
       "ghost", "<gazebo> <joint> 'g' names unknown link 'ghost'"},
      {"GazeboJointWithoutChild",
       two_links(kJointA + kJointB + "  <gazebo><joint name=\"g\" type=\"revolute\"><parent>b</parent></joint></gazebo>\n"),
       "name=\"g\"", "<gazebo> <joint> 'g' needs a <child> element"},
      {"GazeboPoseRelativeToAnotherFrame",
       two_links(kJointA + kJointB + "  <gazebo><joint name=\"g\" type=\"revolute\"><parent>b</parent><child>base</child>\n<pose relative_to=\"a\">0 0 0 0 0 0</pose></joint></gazebo>\n"),
       "relative_to", "only poses in the child link's frame are read"},
      {"GazeboPoseFiveNumbers",
       two_links(kJointA + kJointB + "  <gazebo><joint name=\"g\" type=\"revolute\"><parent>b</parent><child>base</child>\n<pose>0 0 0 0 0</pose></joint></gazebo>\n"),
       "<pose>", "<pose> must be 6 finite numbers, not '0 0 0 0 0'"},
      {"MissingMeshWhenNeeded",
       test::robot("  <link name=\"base\">\n<visual><geometry>\n<mesh filename=\"meshes/nothing.stl\"/></geometry></visual></link>\n"),
       "nothing.stl", "link 'base': mesh file 'meshes/nothing.stl' does not exist", true},
      {"UnknownLoopType",
       two_links(kJointA + kJointB + "  <loop name=\"l\" type=\"screw\"><predecessor link=\"b\"/><successor link=\"base\"/></loop>\n"),
       "screw", "loop 'l' has unknown type 'screw'"},
      {"UniversalWithoutAxis2",
       two_links(kJointA + kJointB + "  <loop name=\"u\" type=\"universal\"><predecessor link=\"b\"/><successor link=\"base\"/><axis xyz=\"0 0 1\"/></loop>\n"),
       "name=\"u\"", "universal loop 'u' needs an <axis2> element"},
      {"UniversalAxesNotPerpendicular",
       two_links(kJointA + kJointB + "  <loop name=\"u\" type=\"universal\"><predecessor link=\"b\"/><successor link=\"base\"/><axis xyz=\"0 0 1\"/><axis2 xyz=\"0 1 1\"/></loop>\n"),
       "name=\"u\"", "must be perpendicular"},
      {"DistanceWithoutLength",
       two_links(kJointA + kJointB + "  <loop name=\"d\" type=\"distance\"><predecessor link=\"b\"/><successor link=\"base\"/></loop>\n"),
       "name=\"d\"", "distance loop 'd' needs a <length"},
      {"ZeroMassMovingLink",
       test::robot("  <link name=\"base\"/>\n  <link name=\"a\"><inertial><mass value=\"0\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n" + kJointA),
       "<link name=\"a\">", "link 'a' moves (joint 'ja') but has zero mass"},
      {"MassMissingOnMovingLink", test::robot("  <link name=\"base\"/>\n  <link name=\"a\"/>\n" + kJointA),
       "<link name=\"a\"/>", "link 'a' moves (joint 'ja') but has zero mass"},
      {"NegativeMass",
       test::robot("  <link name=\"base\"/>\n  <link name=\"a\"><inertial><mass value=\"-2\"/>\n<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n" + kJointA),
       "<inertia ixx=\"1\"", "link 'a' has negative mass -2 kg"},
      {"InertiaNotPositiveDefinite",
       test::robot("  <link name=\"base\"/>\n  <link name=\"a\"><inertial><mass value=\"1\"/>\n<inertia ixx=\"1\" ixy=\"2\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n" + kJointA),
       "ixy=\"2\"", "link 'a' has an inertia that is not positive definite"},
      {"ZeroAxisOnJoint",
       two_links("  <joint name=\"ja\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/>\n<axis xyz=\"0 0 0\"/><limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n" + kJointB),
       "<axis xyz=\"0 0 0\"/>", "joint 'ja' has a zero <axis>"},
      {"ZeroAxisOnLoop",
       two_links(kJointA + kJointB + "  <loop name=\"l\" type=\"revolute\"><predecessor link=\"b\"/><successor link=\"base\"/>\n<axis xyz=\"0 0 0\"/></loop>\n"),
       "<axis xyz=\"0 0 0\"/>", "loop 'l' has a zero <axis>"},
      {"MalformedNumber",
       two_links(kJointA + kJointB + "  <loop name=\"l\" type=\"spherical\"><predecessor link=\"b\">\n<origin xyz=\"1 two 3\"/></predecessor><successor link=\"base\"/></loop>\n"),
       "two", "attribute 'xyz' of <origin> must be 3 finite numbers"},
      {"NotANumberMass",
       test::robot("  <link name=\"base\"/>\n  <link name=\"a\"><inertial>\n<mass value=\"nan\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n" + kJointA),
       "nan", "attribute 'value' of <mass> must be 1 finite number, not 'nan'"},
      {"JointOriginWithTwoNumbers",
       two_links("  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/>\n<origin xyz=\"1 2\"/></joint>\n" + kJointB),
       "xyz=\"1 2\"", "attribute 'xyz' of <origin> must be 3 numbers, not '1 2'"},
      {"LoopWithinOneBody",
       two_links(kJointA + "  <joint name=\"jb\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n" +
                 "  <loop name=\"l\" type=\"spherical\"><predecessor link=\"a\"/><successor link=\"b\"/></loop>\n"),
       "name=\"l\"", "welded into the same body"},
      {"CycleOfTreeJoints",
       test::robot(test::massive_link("a") + test::massive_link("b") + "  <link name=\"base\"/>\n" +
                   "  <joint name=\"j1\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/></joint>\n" +
                   "  <joint name=\"j2\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>\n" +
                   "  <joint name=\"j3\" type=\"continuous\"><parent link=\"b\"/><child link=\"base\"/></joint>\n"),
       "name=\"j1\"", "the tree joints form a cycle"},
      {"TwoRoots", test::robot("  <link name=\"base\"/>\n  <link name=\"loose\"/>\n"), "loose",
       "link 'loose' has no parent joint, but link 'base' is already the root"},
      {"UrdfdomRevoluteWithoutLimit",
       two_links("  <joint name=\"ja\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/></joint>\n" + kJointB),
       "name=\"ja\"", "REVOLUTE but it does not specify limits"},
      {"MimicOfUnknownJoint",
       two_links(kJointA + "  <joint name=\"jb\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/>\n<mimic joint=\"nope\"/></joint>\n"),
       "nope", "joint 'jb' <mimic> names unknown joint 'nope'"},
  };
}

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ThrowsOneLineErrorAtTheElement) {
  const BadCase& c = GetParam();
  Diagnostics d;
  try {
    UrdfOptions o;
    o.missing_mesh_is_error = c.meshes_needed;
    build_model(test::parse(c.xml, d, o), d);
    FAIL() << "no error for " << c.name;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.where().file, "test.urdf");
    EXPECT_EQ(e.where().line, test::line_of(c.xml, c.line_marker)) << what;
    EXPECT_NE(what.find(c.message), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
    EXPECT_EQ(what.rfind("test.urdf:" + std::to_string(e.where().line) + ": error: ", 0), 0u) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(Urdf, BadInput, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

// Closures loopsim does not read, and data it repairs: one warning each at the element, and with
// --strict the same text as the error.
std::vector<BadCase> warning_cases() {
  return {
      {"GazeboJointOfUnreadType",
       two_links(kJointA + kJointB + "  <gazebo>\n<joint name=\"g\" type=\"gearbox\"><parent>b</parent><child>base</child></joint></gazebo>\n"),
       "gearbox", "<gazebo> <joint> 'g' has type 'gearbox', which loopsim does not read"},
      {"GazeboClosedLoopPlugin",
       two_links(kJointA + kJointB + "  <gazebo>\n<plugin name=\"loop_b\" filename=\"libclosed_loop_plugin.so\"><joint>jx</joint><parent>b</parent><child>base</child></plugin></gazebo>\n"),
       "libclosed_loop_plugin", "<gazebo> <plugin> 'loop_b' (libclosed_loop_plugin.so) closes loops in Gazebo at run time: not read"},
      {"UnknownClosureLikeElement",
       two_links(kJointA + kJointB + "  <drake:linear_bushing_rpy>\n<drake:bushing_frameA name=\"b\"/></drake:linear_bushing_rpy>\n"),
       "<drake:linear_bushing_rpy>", "unknown element <drake:linear_bushing_rpy> in <robot> is ignored: it looks like a loop closure or coupling, which is not read"},
      {"UrdfdomConstraintOfTypeLink",
       two_links(kJointA + kJointB + "  <constraint name=\"rod\" type=\"link\"><parent link=\"b\"/><child link=\"base\"/></constraint>\n"),
       "name=\"rod\"", "<constraint> 'rod' has type 'link'"},
      {"SecondParent",
       two_links(kJointA + kJointB + "  <joint name=\"jc\" type=\"continuous\"><parent link=\"base\"/><child link=\"b\"/></joint>\n"),
       "name=\"jc\"", "link 'b' is the child of two joints, 'jb' (line 7) and 'jc'; URDF allows one parent: joint 'jc' is read as a loop closure"},
      {"TransmissionCouplingJoints",
       two_links(kJointA + kJointB + "  <transmission name=\"diff\"><joint name=\"ja\"/><joint name=\"jb\"/></transmission>\n"),
       "name=\"diff\"", "<transmission> 'diff' couples joints 'ja' and 'jb': not read"},
      {"InertiaTriangleInequalityRepaired",
       test::robot("  <link name=\"base\"/>\n  <link name=\"a\"><inertial><mass value=\"1\"/>\n<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"3\"/></inertial></link>\n" + kJointA),
       "izz=\"3\"", "violates the triangle inequality J1 + J2 >= J3 (principal moments 1, 1, 3 kg·m², by 33.33 % of J3): repaired to 1.5, 1.5, 3"},
      {"MasslessLinkGivenAFloor",
       two_links(kJointA + kJointB + "  <link name=\"c\"/>\n" + "  <joint name=\"jc\" type=\"continuous\"><parent link=\"b\"/><child link=\"c\"/></joint>\n"),
       "<link name=\"c\"/>", "link 'c' moves (joint 'jc') but has zero mass: given 0.001 kg"},
      {"MissingMesh",
       test::robot("  <link name=\"base\">\n<visual><geometry>\n<mesh filename=\"meshes/nothing.stl\"/></geometry></visual></link>\n"),
       "nothing.stl", "link 'base': mesh file 'meshes/nothing.stl' does not exist"},
      {"MissingPackageMesh",
       test::robot("  <link name=\"base\">\n<collision><geometry>\n<mesh filename=\"package://nopkg/x.dae\"/></geometry></collision></link>\n"),
       "nopkg", "mesh file 'package://nopkg/x.dae' does not exist"},
  };
}

class WarnedInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(WarnedInput, WarnsOnceAtTheElementAndStrictMakesItTheError) {
  const BadCase& c = GetParam();
  Diagnostics d;
  test::build(c.xml, d);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].where.line, test::line_of(c.xml, c.line_marker)) << d.warnings[0].str();
  EXPECT_NE(d.warnings[0].message.find(c.message), std::string::npos) << d.warnings[0].str();
  const auto dir = test::fresh_dir("warned_" + c.name);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "m.urdf") << c.xml;
  UrdfOptions strict;
  strict.strict = true;
  Diagnostics d2;
  try {
    load_model((dir / "m.urdf").string(), strict, d2);
    ADD_FAILURE() << "no error with --strict";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, test::line_of(c.xml, c.line_marker));
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(an error with --strict)"), std::string::npos);
    EXPECT_TRUE(d2.warnings.empty());  // the warning became the error, not both
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Urdf, WarnedInput, ::testing::ValuesIn(warning_cases()),
                         [](const auto& info) { return info.param.name; });

TEST(BadInputFile, MissingFileNamesTheFile) {
  Diagnostics d;
  try {
    parse_urdf_file("/nonexistent/robot.urdf", {}, d);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/robot.urdf:0: error: no such file");
  }
}

TEST(BadInputFile, SingularInertiaIsAWarningNotAnError) {
  // Planar models (the grbda leg linkage) write only izz: usable when joints fix the other axes.
  Diagnostics d;
  const std::string xml = test::robot(
      "  <link name=\"base\"/>\n  <link name=\"a\"><inertial><mass value=\"1\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"1\"/></inertial></link>\n" +
      kJointA);
  EXPECT_NO_THROW(test::build(xml, d));
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].message.find("singular inertia"), std::string::npos);
}

}  // namespace
}  // namespace loopsim
