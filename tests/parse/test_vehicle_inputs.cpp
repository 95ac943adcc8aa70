// Bad vehicle input — the URDF elements <bump_stop>, <antiroll_bar>, <tire>, <driver>,
// damping_degressivity, and the scene blocks vehicle, tires, steering, speed_control,
// equilibrium, outputs.channels — is one InputError "FILE:LINE: error: ..." naming the element,
// raised where the problem is first visible (parser, model builder, make_effects, Simulation).
// And the new elements are read into RobotSpec and Model with their values.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "dynamics/effects.hpp"
#include "parse/scene_yaml.hpp"
#include "sim/simulation.hpp"
#include "test_util.hpp"
#include "vehicle/vehicle_channels.hpp"

namespace loopsim {
namespace {

// The error contract every case checks: file, line, message part, one line, compiler-style prefix.
void expect_input_error(const std::function<void()>& f, const std::string& file, int line, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no error; expected '" << message << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.where().file, file) << what;
    EXPECT_EQ(e.where().line, line) << what;
    EXPECT_GT(line, 0) << "the case must locate its line";
    EXPECT_NE(what.find(message), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
    EXPECT_EQ(what.rfind(file + ":" + std::to_string(e.where().line) + ": error: ", 0), 0u) << what;
  }
}

// ---------------------------------------------------------------------------------------------
// URDF

struct BadCase {
  std::string name;
  std::string xml;
  std::string line_marker;  // text on the line the error must point at
  std::string message;      // expected part of the message
};

// base (ground), three moving links a, b, c; a and b on continuous joints, c on a prismatic one.
std::string vehicle_links(const std::string& more) {
  return test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") + test::massive_link("b") + test::massive_link("c") +
                     "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"jb\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 1 0\"/></joint>\n"
                     "  <joint name=\"jc\" type=\"prismatic\"><parent link=\"base\"/><child link=\"c\"/><axis xyz=\"1 0 0\"/>"
                     "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n" +
                     more);
}

const std::string kTireGroups =
    "<vertical stiffness=\"2e5\"/><cornering nominal_load=\"3000\" c1=\"8e4\" c2=\"1.5e5\"/>";

std::vector<BadCase> urdf_cases() {
  return {
      {"BumpStopWithoutMinLength",
       vehicle_links("  <bump_stop name=\"bs\" stiffness=\"1000\" max_length=\"0.6\">\n"
                     "    <predecessor link=\"a\"/><successor link=\"b\"/></bump_stop>\n"),
       "name=\"bs\"", "<bump_stop> 'bs' needs a 'min_length' attribute"},
      {"BumpStopMaxBelowMin",
       vehicle_links("  <bump_stop name=\"bs\" stiffness=\"1000\" min_length=\"0.6\" max_length=\"0.4\">\n"
                     "    <predecessor link=\"a\"/><successor link=\"b\"/></bump_stop>\n"),
       "name=\"bs\"", "bump_stop 'bs' needs stiffness >= 0 and 0 <= min_length <= max_length"},
      {"BumpStopOnUnknownLink",
       vehicle_links("  <bump_stop name=\"bs\" stiffness=\"1000\" min_length=\"0.4\" max_length=\"0.6\">\n"
                     "    <predecessor link=\"a\"/>\n    <successor link=\"knuckle\"/></bump_stop>\n"),
       "knuckle", "bump_stop 'bs' <successor> names unknown link 'knuckle'"},
      {"AntiRollBarLeftAndRightOnOneBody",
       vehicle_links("  <antiroll_bar name=\"arb\" stiffness=\"5000\">\n    <frame link=\"c\"/>\n"
                     "    <left link=\"a\"/><right link=\"a\"/></antiroll_bar>\n"),
       "name=\"arb\"", "antiroll_bar 'arb' needs its frame, left and right links on three different bodies"},
      {"AntiRollBarWithoutFrame",
       vehicle_links("  <antiroll_bar name=\"arb\" stiffness=\"5000\">\n"
                     "    <left link=\"a\"/><right link=\"b\"/></antiroll_bar>\n"),
       "name=\"arb\"", "antiroll_bar 'arb' needs a <frame> element"},
      {"TireWithoutRadius",
       vehicle_links("  <tire name=\"fl\" link=\"a\">\n    " + kTireGroups + "</tire>\n"), "name=\"fl\"",
       "<tire> 'fl' needs a 'radius' attribute"},
      {"TireWithZeroAxis",
       // The message points at the <tire> line (the builder keeps no line for <axis>).
       vehicle_links("  <tire name=\"fl\" link=\"a\" radius=\"0.3\">\n    <axis xyz=\"0 0 0\"/>" + kTireGroups + "</tire>\n"),
       "name=\"fl\"", "tire 'fl' has a zero <axis>"},
      {"TireOnUnknownLink",
       vehicle_links("  <tire name=\"fl\" link=\"wheel_fl\" radius=\"0.3\">\n    " + kTireGroups + "</tire>\n"), "wheel_fl",
       "<tire> 'fl' names unknown link 'wheel_fl'"},
      {"TireOnGroundLink",
       vehicle_links("  <tire name=\"fl\" link=\"base\" radius=\"0.3\">\n    " + kTireGroups + "</tire>\n"), "name=\"fl\"",
       "tire 'fl' is on link 'base', which is welded to the ground"},
      {"TireWithZeroRadius",
       vehicle_links("  <tire name=\"fl\" link=\"a\" radius=\"0\">\n    " + kTireGroups + "</tire>\n"), "name=\"fl\"",
       "tire 'fl' needs radius > 0"},
      {"TireDeclaredTwice",
       vehicle_links("  <tire name=\"fl\" link=\"a\" radius=\"0.3\">" + kTireGroups + "</tire>\n" +
                     "  <tire name=\"fl\" link=\"b\" radius=\"0.3\">" + kTireGroups + "</tire>\n"),
       "link=\"b\" radius", "tire 'fl' is declared twice"},
      {"DriverOnUnknownJoint", vehicle_links("  <driver name=\"steer\" joint=\"rack\"/>\n"), "name=\"steer\"",
       "driver 'steer' names unknown joint 'rack'"},
      {"DriverWithoutJoint", vehicle_links("  <driver name=\"steer\"/>\n"), "name=\"steer\"",
       "<driver> 'steer' needs a 'joint' attribute"},
      {"DriverOnFloatingJoint",
       test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") +
                   "  <joint name=\"free\" type=\"floating\"><parent link=\"base\"/><child link=\"a\"/></joint>\n"
                   "  <driver name=\"steer\" joint=\"free\"/>\n"),
       "name=\"steer\"", "driver 'steer' relates joint 'free', which has no single coordinate (it is floating)"},
      {"DriverOnPlanarJoint",
       test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") +
                   "  <joint name=\"slab\" type=\"planar\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n"
                   "  <driver name=\"steer\" joint=\"slab\"/>\n"),
       "name=\"steer\"", "driver 'steer' relates joint 'slab', which has no single coordinate (it is planar)"},
      {"DriverOnSphericalLoop",
       // Spherical joints exist only as loops in URDF; a driver needs a joint or loop with one
       // coordinate.
       vehicle_links("  <loop name=\"ball\" type=\"spherical\"><predecessor link=\"b\"/><successor link=\"c\"/></loop>\n"
                     "  <driver name=\"steer\" joint=\"ball\"/>\n"),
       "name=\"steer\"", "driver 'steer' relates joint 'ball', which has no single coordinate (it is spherical)"},
      {"NegativeDampingDegressivity",
       vehicle_links("  <spring_damper name=\"strut\" stiffness=\"3e4\" damping=\"4e3\" damping_degressivity=\"-1.3\" free_length=\"0.6\">\n"
                     "    <predecessor link=\"a\"/><successor link=\"b\"/></spring_damper>\n"),
       "name=\"strut\"", "spring_damper 'strut' needs a non-negative damping_degressivity"},
      {"DampingDegressivityNotANumber",
       vehicle_links("  <spring_damper name=\"strut\" stiffness=\"3e4\" damping=\"4e3\" damping_degressivity=\"soft\" free_length=\"0.6\">\n"
                     "    <predecessor link=\"a\"/><successor link=\"b\"/></spring_damper>\n"),
       "name=\"strut\"", "attribute 'damping_degressivity' of <spring_damper> must be 1 finite number, not 'soft'"},
  };
}

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class BadVehicleUrdf : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadVehicleUrdf, ThrowsOneLineErrorAtTheElement) {
  const BadCase& c = GetParam();
  Diagnostics d;
  expect_input_error([&] { test::build(c.xml, d); }, "test.urdf", test::line_of(c.xml, c.line_marker), c.message);
}

INSTANTIATE_TEST_SUITE_P(Urdf, BadVehicleUrdf, ::testing::ValuesIn(urdf_cases()),
                         [](const auto& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// The new elements as read

const std::string kVehicleElements = test::robot(R"(  <link name="world"/>
  <link name="chassis"><inertial><mass value="1200"/><inertia ixx="400" ixy="0" ixz="0" iyy="1500" iyz="0" izz="1600"/></inertial></link>
  <link name="arb_mount"/>
  <link name="knuckle_l"><inertial><mass value="30"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="knuckle_r"><inertial><mass value="30"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="rack"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="chassis"/></joint>
  <joint name="mount" type="fixed"><parent link="chassis"/><child link="arb_mount"/><origin xyz="0.5 0 0.1" rpy="0 0.2 0"/></joint>
  <joint name="susp_l" type="prismatic"><parent link="chassis"/><child link="knuckle_l"/><origin xyz="1.2 0.7 -0.2"/>
    <axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="susp_r" type="prismatic"><parent link="chassis"/><child link="knuckle_r"/><origin xyz="1.2 -0.7 -0.2"/>
    <axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="steering_rack" type="prismatic"><parent link="chassis"/><child link="rack"/><origin xyz="1.1 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <spring_damper name="strut_l" stiffness="29770" damping="4352.5" damping_degressivity="1.3" free_length="0.6034">
    <predecessor link="chassis"><origin xyz="1.2 0.6 0.3"/></predecessor>
    <successor link="knuckle_l"><origin xyz="0 -0.1 0"/></successor>
  </spring_damper>
  <bump_stop name="bump_l" stiffness="59540" min_length="0.43" max_length="0.53">
    <predecessor link="chassis"><origin xyz="1.2 0.6 0.3"/></predecessor>
    <successor link="knuckle_l"><origin xyz="0 -0.1 0.01"/></successor>
  </bump_stop>
  <antiroll_bar name="front_arb" stiffness="82370">
    <frame link="arb_mount"/>
    <left link="knuckle_l"><origin xyz="0.13 -0.2 -0.07"/></left>
    <right link="knuckle_r"><origin xyz="0.13 0.2 -0.07"/></right>
  </antiroll_bar>
  <tire name="fl" link="knuckle_l" radius="0.3186" width="0.225">
    <origin xyz="0 0.1 0"/>
    <axis xyz="0 2 0"/>
    <vertical stiffness="310526" damping="1000"/>
    <rolling_resistance coefficient="0.01"/>
    <cornering nominal_load="3089.1" c1="87137" c2="157052"/>
    <fiala umax="1.0" umin="0.8" cslip="156000"/>
  </tire>
  <driver name="steering" joint="steering_rack"/>
)");

TEST(VehicleElements, AreReadIntoTheSpecWithTheirValues) {
  Diagnostics d;
  const RobotSpec spec = test::parse(kVehicleElements, d);
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().str();
  ASSERT_EQ(spec.spring_dampers.size(), 1u);
  const SpringDamperSpec& sd = spec.spring_dampers[0];
  EXPECT_EQ(sd.stiffness, 29770);
  EXPECT_EQ(sd.damping, 4352.5);
  EXPECT_EQ(sd.degressivity, 1.3);
  EXPECT_EQ(sd.free_length, 0.6034);

  ASSERT_EQ(spec.bump_stops.size(), 1u);
  const BumpStopSpec& bs = spec.bump_stops[0];
  EXPECT_EQ(bs.name, "bump_l");
  EXPECT_EQ(bs.where.line, test::line_of(kVehicleElements, "<bump_stop"));
  EXPECT_EQ(bs.predecessor, "chassis");
  EXPECT_EQ(bs.successor, "knuckle_l");
  EXPECT_EQ(bs.p_P, Vec3(1.2, 0.6, 0.3));
  EXPECT_EQ(bs.p_S, Vec3(0, -0.1, 0.01));
  EXPECT_EQ(bs.stiffness, 59540);
  EXPECT_EQ(bs.min_length, 0.43);
  EXPECT_EQ(bs.max_length, 0.53);

  ASSERT_EQ(spec.antiroll_bars.size(), 1u);
  const AntiRollBarSpec& a = spec.antiroll_bars[0];
  EXPECT_EQ(a.name, "front_arb");
  EXPECT_EQ(a.frame, "arb_mount");
  EXPECT_EQ(a.left, "knuckle_l");
  EXPECT_EQ(a.right, "knuckle_r");
  EXPECT_EQ(a.p_L, Vec3(0.13, -0.2, -0.07));
  EXPECT_EQ(a.p_R, Vec3(0.13, 0.2, -0.07));
  EXPECT_EQ(a.stiffness, 82370);

  ASSERT_EQ(spec.tires.size(), 1u);
  const TireSpec& t = spec.tires[0];
  EXPECT_EQ(t.name, "fl");
  EXPECT_EQ(t.link, "knuckle_l");
  EXPECT_EQ(t.radius, 0.3186);
  EXPECT_EQ(t.width, 0.225);
  EXPECT_EQ(t.center, Vec3(0, 0.1, 0));
  EXPECT_EQ(t.axis, Vec3(0, 2, 0)) << "as written; the builder normalizes";
  const std::map<std::string, std::map<std::string, double>> groups = {
      {"vertical", {{"stiffness", 310526}, {"damping", 1000}}},
      {"rolling_resistance", {{"coefficient", 0.01}}},
      {"cornering", {{"nominal_load", 3089.1}, {"c1", 87137}, {"c2", 157052}}},
      {"fiala", {{"umax", 1.0}, {"umin", 0.8}, {"cslip", 156000}}}};
  EXPECT_EQ(t.groups, groups);
  ASSERT_EQ(t.group_where.size(), 4u);
  EXPECT_EQ(t.group_where.at("cornering").line, test::line_of(kVehicleElements, "<cornering"));
  EXPECT_EQ(t.group_where.at("fiala").line, test::line_of(kVehicleElements, "<fiala"));

  ASSERT_EQ(spec.drivers.size(), 1u);
  EXPECT_EQ(spec.drivers[0].name, "steering");
  EXPECT_EQ(spec.drivers[0].joint, "steering_rack");
}

TEST(VehicleElements, BecomeModelElementsOnTheirBodies) {
  const Model m = test::build(kVehicleElements);
  const int chassis = m.find_body("chassis"), kl = m.find_body("knuckle_l"), kr = m.find_body("knuckle_r");
  ASSERT_GE(chassis, 0);
  ASSERT_GE(kl, 0);
  ASSERT_GE(kr, 0);
  ASSERT_EQ(m.bump_stops.size(), 1u);
  EXPECT_EQ(m.bump_stops[0].body_i, chassis);
  EXPECT_EQ(m.bump_stops[0].body_j, kl);
  ASSERT_EQ(m.antiroll_bars.size(), 1u);
  const AntiRollBar& a = m.antiroll_bars[0];
  EXPECT_EQ(a.frame, chassis) << "arb_mount is welded to the chassis";
  EXPECT_EQ(a.left, kl);
  EXPECT_EQ(a.right, kr);
  // The frame link's z axis and origin in the chassis body's axes (the chassis inertial has no
  // offset, so its body frame is its link frame): pitched by 0.2 rad about y.
  EXPECT_LT((a.up - Vec3(std::sin(0.2), 0, std::cos(0.2))).norm(), 1e-15);
  EXPECT_LT((a.o - Vec3(0.5, 0, 0.1)).norm(), 1e-15);
  ASSERT_EQ(m.tires.size(), 1u);
  EXPECT_EQ(m.tires[0].body, kl);
  EXPECT_LT((m.tires[0].axis - Vec3::UnitY()).norm(), 1e-15) << "normalized";
  EXPECT_EQ(m.tires[0].groups.at("vertical").at("stiffness"), 310526);
  ASSERT_EQ(m.drivers.size(), 1u);
  EXPECT_EQ(m.joints[m.drivers[0].joint].name, "steering_rack");
  EXPECT_EQ(m.drivers[0].row, m.ncn() - 1);
  EXPECT_EQ(m.spring_dampers[0].degressivity, 1.3);
}

// ---------------------------------------------------------------------------------------------
// Scenes

// A small car-like model: a floating chassis with a steering rack (driven) and one tyre `fl` on a
// knuckle; the tyre carries exactly the groups each test needs.
std::string car(const std::string& tire_groups = "<vertical stiffness=\"2e5\"/>\n"
                                                 "    <cornering nominal_load=\"3000\" c1=\"8e4\" c2=\"1.5e5\"/>\n"
                                                 "    <fiala umax=\"1\" umin=\"0.8\"/>\n",
                bool with_tire = true) {
  return test::robot(R"(  <link name="world"/>
  <link name="chassis"><inertial><mass value="1000"/><inertia ixx="400" ixy="0" ixz="0" iyy="1500" iyz="0" izz="1600"/></inertial></link>
  <link name="knuckle"><inertial><mass value="30"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="rack"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="chassis"/><origin xyz="0 0 0.5"/></joint>
  <joint name="susp" type="prismatic"><parent link="chassis"/><child link="knuckle"/><origin xyz="1.2 0.7 -0.2"/>
    <axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="steering_rack" type="prismatic"><parent link="chassis"/><child link="rack"/><origin xyz="1.1 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <driver name="steering" joint="steering_rack"/>
)" + (with_tire ? "  <tire name=\"fl\" link=\"knuckle\" radius=\"0.3\" width=\"0.2\">\n    " + tire_groups + "  </tire>\n"
                 : std::string()));
}

Scene scene_of(const std::string& yaml) { return parse_scene_string(yaml, "v.yaml", "/scenes", {}); }

// Each scene case: what the scene says, the model it runs on, and what must fail.
struct SceneCase {
  std::string name;
  std::string yaml;
  std::string line_marker;  // text on the scene line the error must point at
  std::string message;
};

const std::string kHead = "model: car.urdf\nvehicle: {chassis: chassis}\n";

// Errors of the scene text itself (parse_scene_string).
std::vector<SceneCase> parse_cases() {
  return {
      {"SteeringWithoutDriver", kHead + "steering:\n  ratio: 16\n  linkage_gain_deg_per_mm: -0.27\n  handwheel_deg: [[0, 0], [1, 45]]\n",
       "ratio: 16", "'steering' needs 'driver'"},
      {"SteeringWithZeroLinkageGain",
       kHead + "steering:\n  driver: steering\n  linkage_gain_deg_per_mm: 0\n  handwheel_deg: [[0, 0], [1, 45]]\n",
       "linkage_gain_deg_per_mm", "'steering.linkage_gain_deg_per_mm' must not be zero"},
      {"SpeedControlWithBothSpeeds", kHead + "speed_control:\n  speed_km_h: 80\n  speed_m_s: 22.2\n", "speed_km_h",
       "'speed_control' needs exactly one of 'speed_km_h' and 'speed_m_s'"},
      {"SpeedControlWithoutSpeed", kHead + "speed_control:\n  kp: 2\n", "kp: 2",
       "'speed_control' needs exactly one of 'speed_km_h' and 'speed_m_s'"},
      {"UnknownTyreModel", kHead + "tires:\n  model: magic\n", "magic",
       "unknown tyre model 'magic' in 'tires.model' (known: linear, bilinear, fiala, pacejka, ua)"},
      {"NegativeBrakeTorque", kHead + "tires:\n  model: fiala\n  brake_torque_n_m: [[0, 0], [1, -100]]\n", "brake_torque_n_m",
       "'tires.brake_torque_n_m' needs brake torques >= 0 (N m; the brake opposes the spin)"},
      {"BrakeTorqueTimesGoBack", kHead + "tires:\n  brake_torque_n_m: [[1, 0], [0.5, 100]]\n", "brake_torque_n_m",
       "'tires.brake_torque_n_m[1]' has t = 0.5 after t = 1; times must increase strictly"},
      {"BrakeFrontShareAboveOne", kHead + "tires:\n  brake_front_share: 1.5\n", "1.5", "'tires.brake_front_share' must be in [0, 1]"},
      {"UnknownVehicleKey", "model: car.urdf\nvehicle:\n  body: chassis\n", "body:", "unknown key 'vehicle.body' (known: chassis)"},
      {"EquilibriumEnabledNotABoolean", kHead + "equilibrium:\n  enabled: maybe\n", "maybe",
       "'equilibrium.enabled' must be true or false, not 'maybe'"},
      {"InitialVelocityNotAVector", kHead + "initial:\n  velocity: [22.2, 0]\n", "velocity",
       "'initial.velocity' must be a list of 3 numbers"},
  };
}

void PrintTo(const SceneCase& c, std::ostream* os) { *os << c.name; }

class BadVehicleSceneText : public ::testing::TestWithParam<SceneCase> {};

TEST_P(BadVehicleSceneText, ThrowsOneLineErrorAtTheKey) {
  const SceneCase& c = GetParam();
  expect_input_error([&] { scene_of(c.yaml); }, "v.yaml", test::line_of(c.yaml, c.line_marker), c.message);
}

INSTANTIATE_TEST_SUITE_P(Scene, BadVehicleSceneText, ::testing::ValuesIn(parse_cases()),
                         [](const auto& info) { return info.param.name; });

// Errors of the scene against the model (make_effects).
std::vector<SceneCase> effects_cases() {
  return {
      {"SteeringNamedWithoutBlock", kHead + "effects: [gravity, steering]\n", "effects:",
       "effect 'steering' is named but the scene has no 'steering' block"},
      {"SteeringNamesUnknownDriver",
       kHead + "effects: [steering]\nsteering:\n  driver: wheel\n  linkage_gain_deg_per_mm: -0.27\n  handwheel_deg: [[0, 0], [1, 45]]\n",
       "steering:", "steering names unknown driver 'wheel'"},
      {"SpeedControlNamedWithoutBlock", kHead + "effects: [speed_control]\n", "effects:",
       "effect 'speed_control' is named but the scene has no 'speed_control' block"},
      {"SpeedControlDrivesUnknownTire", kHead + "effects: [tires, speed_control]\nspeed_control:\n  speed_km_h: 80\n  driven: [fl, rr]\n",
       "speed_control:", "speed_control.driven names unknown tire 'rr'"},
      {"SpeedControlWithoutChassis", "model: car.urdf\neffects: [speed_control]\nspeed_control: {speed_m_s: 20}\n", "speed_control:",
       "speed_control needs 'vehicle: {chassis: LINK}' in the scene"},
      {"ChassisUnknownLink", "model: car.urdf\nvehicle: {chassis: body}\neffects: [aero]\naero: {cd_area: 0.7}\n", "vehicle:",
       "vehicle.chassis names unknown link 'body'"},
      {"AeroNamedWithoutBlock", kHead + "effects: [aero]\n", "effects:", "effect 'aero' is named but the scene has no 'aero' block"},
  };
}

class BadVehicleSceneEffects : public ::testing::TestWithParam<SceneCase> {};

TEST_P(BadVehicleSceneEffects, ThrowsOneLineErrorAtTheSceneKey) {
  const SceneCase& c = GetParam();
  const Model m = test::build(car());
  const Scene s = scene_of(c.yaml);
  expect_input_error([&] { make_effects(m, s); }, "v.yaml", test::line_of(c.yaml, c.line_marker), c.message);
}

INSTANTIATE_TEST_SUITE_P(Scene, BadVehicleSceneEffects, ::testing::ValuesIn(effects_cases()),
                         [](const auto& info) { return info.param.name; });

TEST(BadVehicleScene, TiresEffectOnAModelWithoutTires) {
  const Model m = test::build(car("", false));
  const std::string yaml = kHead + "effects: [gravity, tires]\n";
  const Scene s = scene_of(yaml);
  expect_input_error([&] { make_effects(m, s); }, "v.yaml", test::line_of(yaml, "effects:"),
                     "effect 'tires' is named but test.urdf has no <tire>");
}

// A tyre lacking the parameter group its model needs: the error is in the model file, at the tyre,
// and names the tyre, the group and the model.
TEST(BadVehicleScene, TireWithoutTheGroupItsModelNeeds) {
  struct Case {
    std::string law, groups, message;
  };
  const std::string vertical = "<vertical stiffness=\"2e5\"/>\n    ";
  const std::string cornering = "<cornering nominal_load=\"3000\" c1=\"8e4\" c2=\"1.5e5\"/>\n    ";
  const Case cases[] = {
      {"fiala", vertical + cornering, "tire 'fl' needs <fiala umax=\"...\"/> for the fiala tyre model"},
      {"bilinear", vertical + cornering, "tire 'fl' needs <bilinear mu=\"...\"/> for the bilinear tyre model"},
      {"pacejka", vertical + cornering, "tire 'fl' needs <pacejka fz0=\"...\"/> for the pacejka tyre model"},
      {"ua", vertical, "tire 'fl' needs <ua calpha=\"...\"/> for the ua tyre model"},
      {"linear", vertical, "tire 'fl' needs <cornering nominal_load=\"...\"/> for the linear tyre model"},
      {"linear", cornering, "tire 'fl' needs <vertical stiffness=\"...\"/>"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.law + ": " + c.message);
    const std::string xml = car(c.groups);
    const Model m = test::build(xml);
    const std::string yaml = kHead + "effects: [tires]\ntires: {model: " + c.law + "}\n";
    const Scene s = scene_of(yaml);
    expect_input_error([&] { make_effects(m, s); }, "test.urdf", test::line_of(xml, "<tire name=\"fl\""), c.message);
  }
}

TEST(BadVehicleScene, ImpossibleTireParameterPointsAtItsGroup) {
  const std::string xml = car("<vertical stiffness=\"2e5\"/>\n    <cornering nominal_load=\"3000\" c1=\"-8e4\" c2=\"1.5e5\"/>\n");
  const Model m = test::build(xml);
  const std::string yaml = kHead + "effects: [tires]\ntires: {model: linear}\n";
  const Scene s = scene_of(yaml);
  expect_input_error([&] { make_effects(m, s); }, "test.urdf", test::line_of(xml, "<cornering"),
                     "tire 'fl' needs <cornering> nominal_load, c1 and c2 > 0");
}

TEST(BadVehicleScene, ChannelsWithoutChassis) {
  const Model m = test::build(car());
  const std::string yaml = "model: car.urdf\neffects: [gravity, tires]\ntires: {model: fiala}\noutputs:\n  every: 0.01\n  channels: true\n";
  const Scene s = scene_of(yaml);
  ASSERT_TRUE(s.outputs.channels);
  Simulation sim(m, s);
  const std::string csv = (std::filesystem::temp_directory_path() / "loopsim_test_vehicle_inputs_channels.csv").string();
  expect_input_error([&] { VehicleChannels channels(sim, csv); }, "v.yaml", test::line_of(yaml, "outputs:"),
                     "outputs.channels needs 'vehicle: {chassis: LINK}' in the scene");
  std::filesystem::remove(csv);
}

TEST(BadVehicleScene, EquilibriumWithoutChassis) {
  const Model m = test::build(car());
  const std::string yaml = "model: car.urdf\neffects: [gravity]\nequilibrium:\n  enabled: true\n";
  const Scene s = scene_of(yaml);
  ASSERT_TRUE(s.equilibrium.enabled);
  Simulation sim(m, s);
  expect_input_error([&] { sim.initial_state(); }, "v.yaml", test::line_of(yaml, "equilibrium:"),
                     "equilibrium needs 'vehicle: {chassis: LINK}' in the scene");
}

TEST(VehicleScene, BlocksAreReadWithTheirValues) {
  const std::string yaml = R"(model: car.urdf
effects: [gravity, tires, steering, speed_control, aero]
vehicle: {chassis: chassis}
tires: {model: pacejka, road_height: 0.02}
steering:
  driver: steering
  ratio: 15
  linkage_gain_deg_per_mm: -0.2729
  handwheel_deg: [[0, 0], [2, 0], [2.2, 45]]
speed_control: {speed_km_h: 72, kp: 3, ki: 0.5, driven: [fl]}
aero: {cd_area: 0.7, density: 1.25}
equilibrium: {enabled: true, tolerance: 1.0e-7, max_iterations: 30}
initial:
  velocity: [20, 0, 0]
outputs: {channels: true}
)";
  const Scene s = scene_of(yaml);
  EXPECT_EQ(s.vehicle.chassis, "chassis");
  EXPECT_EQ(s.vehicle.where.line, 3);
  EXPECT_EQ(s.tires.model, "pacejka");
  EXPECT_EQ(s.tires.road_height, 0.02);
  ASSERT_TRUE(s.steering.has_value());
  EXPECT_EQ(s.steering->driver, "steering");
  EXPECT_EQ(s.steering->ratio, 15);
  EXPECT_EQ(s.steering->linkage_gain_deg_per_mm, -0.2729);
  EXPECT_EQ(s.steering->handwheel_deg, (std::vector<std::pair<double, double>>{{0, 0}, {2, 0}, {2.2, 45}}));
  EXPECT_EQ(s.steering->where.line, 5);
  ASSERT_TRUE(s.speed_control.has_value());
  EXPECT_EQ(s.speed_control->speed, 72 / 3.6);
  EXPECT_EQ(s.speed_control->kp, 3);
  EXPECT_EQ(s.speed_control->ki, 0.5);
  EXPECT_EQ(s.speed_control->driven, std::vector<std::string>{"fl"});
  ASSERT_TRUE(s.aero.has_value());
  EXPECT_EQ(s.aero->cd_area, 0.7);
  EXPECT_EQ(s.aero->density, 1.25);
  EXPECT_TRUE(s.equilibrium.enabled);
  EXPECT_EQ(s.equilibrium.tolerance, 1e-7);
  EXPECT_EQ(s.equilibrium.max_iterations, 30);
  ASSERT_TRUE(s.initial_velocity.has_value());
  EXPECT_EQ(*s.initial_velocity, Vec3(20, 0, 0));
  EXPECT_TRUE(s.outputs.channels);
}

}  // namespace
}  // namespace loopsim
