// Scene files: every key into the Scene, defaults, the model path, --set overrides, and every
// error as one "FILE:LINE: error: MESSAGE" line at the offending key or value.
#include <filesystem>
#include <string>
#include <vector>

#include <cmath>

#include "parse/scene_yaml.hpp"
#include "test_util.hpp"
#include "dynamics/driver_profile.hpp"
#include "vehicle/vehicle_control.hpp"

namespace loopsim {
namespace {

// A scene from text, named t.yaml in the folder /scenes.
Scene parse(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  return parse_scene_string(yaml, "t.yaml", "/scenes", overrides);
}

// The error text parse() throws, or "" when it succeeds.
std::string error_of(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  try {
    parse(yaml, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const std::string kModel = "model: m.urdf\n";
const std::string kSolverKeys =
    "method, integrator, linear, tolerance, step, max_step, projection_tolerance, max_projection_iterations, "
    "projection_stall_factor, baumgarte_alpha, baumgarte_beta";
const std::string kSceneKeys = "model, loops, base, duration, gravity, initial, effects, loads, vehicle, tires, steering, drivers, speed_control, aero, equilibrium, reference, solver, outputs, render, limits, model_overrides";
const std::string kEffects = "gravity, springs, dampers, joint_damping, antiroll, bumpstops, tires, steering, speed_control, aero, joint_springs";

// ---------------------------------------------------------------------------------------------
// Reading

TEST(Scene, BaseAndLoopSidecar) {
  const Scene fixed = parse_scene_string(kModel, "/d/t.yaml", "/d");
  EXPECT_FALSE(fixed.floating_base);  // the default: the root link welded to the ground
  EXPECT_TRUE(fixed.loops.empty());
  const Scene s = parse_scene_string(kModel + "base: floating\nloops: robot.yaml\n", "/d/t.yaml", "/d");
  EXPECT_TRUE(s.floating_base);
  EXPECT_EQ(s.loops, "/d/robot.yaml");  // relative to the scene, like the model
}

TEST(Scene, FullFileFillsEveryField) {
  const std::string file = test::data("scenes/full.yaml");
  const Scene s = parse_scene_file(file);
  const auto at = [&](int line) { return SourceLocation{file, line}; };
  const auto same = [](const SourceLocation& a, const SourceLocation& b) {
    return a.file == b.file && a.line == b.line;
  };

  EXPECT_EQ(s.file, file);
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.model, test::data("scenes") + "/../../../models/examples/four_bar.urdf");
  EXPECT_TRUE(std::filesystem::exists(s.model)) << "resolved against the scene's folder";
  EXPECT_TRUE(same(s.model_where, at(2)));
  EXPECT_EQ(s.duration, 10.0);
  EXPECT_EQ(s.gravity, Vec3(0, -9.81, 0));

  ASSERT_EQ(s.initial.size(), 2u);
  EXPECT_EQ(s.initial.at("crank").position, 0.5);
  EXPECT_EQ(s.initial.at("crank").velocity, -1.0);
  EXPECT_TRUE(same(s.initial.at("crank").where, at(7)));
  EXPECT_FALSE(s.initial.at("rocker").position.has_value());
  EXPECT_EQ(s.initial.at("rocker").velocity, 2.0);
  EXPECT_EQ(s.hold, std::vector<std::string>{"crank"});
  EXPECT_TRUE(same(s.hold_where, at(9)));

  EXPECT_EQ(s.effects, (std::vector<std::string>{"gravity", "springs"}));
  EXPECT_TRUE(same(s.effects_where, at(10)));

  ASSERT_EQ(s.loads.size(), 2u);
  EXPECT_EQ(s.loads[0].joint, "crank");
  EXPECT_EQ(s.loads[0].effort, 0.033);
  EXPECT_TRUE(s.loads[0].table.empty());
  EXPECT_TRUE(same(s.loads[0].where, at(12)));
  EXPECT_EQ(s.loads[1].joint, "j2");
  EXPECT_FALSE(s.loads[1].effort.has_value());
  EXPECT_EQ(s.loads[1].table, (std::vector<std::pair<double, double>>{{0, 0}, {1, 2.5}, {2.5, -1}}));
  EXPECT_TRUE(same(s.loads[1].where, at(13)));

  const SolverSettings& v = s.solver;
  EXPECT_EQ(v.method, Method::Lp);
  EXPECT_EQ(v.integrator, IntegratorKind::Rk4);
  EXPECT_EQ(v.linear, LinearSolverKind::Schur);
  EXPECT_EQ(v.tolerance, 1e-6);
  EXPECT_EQ(v.step, 2e-3);
  EXPECT_EQ(v.max_step, 0.01);
  EXPECT_EQ(v.projection_tolerance, 1e-12);
  EXPECT_EQ(v.max_projection_iterations, 40);
  EXPECT_EQ(v.baumgarte_alpha, 5.0);
  EXPECT_EQ(v.baumgarte_beta, 6.0);
  EXPECT_TRUE(same(v.where, at(15)));

  const OutputSettings& o = s.outputs;
  EXPECT_EQ(o.every, 0.05);
  EXPECT_TRUE(o.all_bodies);
  EXPECT_TRUE(o.bodies.empty());
  EXPECT_FALSE(o.all_joints);
  EXPECT_EQ(o.joints, (std::vector<std::string>{"crank", "rocker"}));
  ASSERT_EQ(o.points.size(), 2u);
  EXPECT_EQ(o.points[0].name, "B0");
  EXPECT_EQ(o.points[0].link, "crank");
  EXPECT_EQ(o.points[0].xyz, Vec3(0, 1, 0));
  EXPECT_TRUE(same(o.points[0].where, at(31)));
  EXPECT_EQ(o.points[1].name, "tip");
  EXPECT_EQ(o.points[1].link, "rocker");
  EXPECT_EQ(o.points[1].xyz, Vec3::Zero()) << "xyz defaults to the link origin";
  EXPECT_TRUE(same(o.where, at(26)));

  EXPECT_TRUE(s.render.enabled);
  EXPECT_EQ(s.render.width, 640);
  EXPECT_EQ(s.render.height, 480) << "the default";
  EXPECT_EQ(s.render.camera_position, Vec3(1, 2, 3));
  EXPECT_EQ(s.render.camera_target, Vec3(0, 0, 0.5));
  EXPECT_EQ(s.render.fov_deg, 30.0) << "a dotted key is the nested setting";
  EXPECT_TRUE(same(s.render.where, at(34)));
}

TEST(Scene, OmittedKeysKeepTheirDefaults) {
  const Scene s = parse(kModel);
  const Scene defaults;
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.model, "/scenes/m.urdf");
  EXPECT_EQ(s.duration, defaults.duration);
  EXPECT_EQ(s.gravity, Vec3(0, 0, -9.81));
  EXPECT_TRUE(s.initial.empty());
  EXPECT_TRUE(s.hold.empty());
  EXPECT_FALSE(s.effects.has_value()) << "no 'effects' key: every effect of the model";
  EXPECT_TRUE(s.loads.empty());
  EXPECT_EQ(s.solver.method, Method::Mlp);
  EXPECT_EQ(s.solver.integrator, IntegratorKind::Dopri5);
  EXPECT_EQ(s.solver.linear, LinearSolverKind::Augmented);
  EXPECT_EQ(s.solver.tolerance, 1e-8);
  EXPECT_EQ(s.solver.step, 1e-3);
  EXPECT_EQ(s.solver.max_step, 0.0);
  EXPECT_EQ(s.solver.projection_tolerance, 1e-10);
  EXPECT_EQ(s.solver.max_projection_iterations, 25);
  EXPECT_EQ(s.outputs.every, 0.01);
  EXPECT_FALSE(s.outputs.all_bodies);
  EXPECT_FALSE(s.outputs.all_joints);
  EXPECT_TRUE(s.outputs.points.empty());
  EXPECT_FALSE(s.render.enabled);
  EXPECT_EQ(s.render.fps, 30.0);
  EXPECT_FALSE(s.render.camera_position.has_value());
  // Sections the file lacks are located at the file, line 0.
  EXPECT_EQ(s.solver.where.prefix(), "t.yaml:0");
  EXPECT_EQ(s.effects_where.prefix(), "t.yaml:0");
}

TEST(Scene, EmptyEffectsListIsNotOmitted) {
  const Scene s = parse(kModel + "effects: []\n");
  ASSERT_TRUE(s.effects.has_value());
  EXPECT_TRUE(s.effects->empty());
}

TEST(Scene, ModelPathIsRelativeToTheSceneUnlessAbsolute) {
  EXPECT_EQ(parse("model: sub/m.urdf\n").model, "/scenes/sub/m.urdf");
  EXPECT_EQ(parse("model: /abs/m.urdf\n").model, "/abs/m.urdf");
  EXPECT_EQ(parse_scene_string(kModel, "x.yaml", "", {}).model, "m.urdf") << "a scene in the working folder";
}

TEST(Scene, MissingFileHasNoLine) {
  const std::string file = test::data("scenes/absent.yaml");
  try {
    parse_scene_file(file);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), file + ":0: error: no such file");
    EXPECT_EQ(e.where().line, 0);
  }
}

// ---------------------------------------------------------------------------------------------
// Errors: each case is a scene and the exact error line it gives.

struct ErrorCase {
  const char* name;
  std::string yaml;
  int line;  // 0: the message has no line
  std::string message;
};

std::ostream& operator<<(std::ostream& out, const ErrorCase& c) { return out << c.name; }

const std::vector<ErrorCase> kErrorCases = {
    // the document
    {"SyntaxUnclosedFlow", kModel + "solver: {method: lp\n", 3, "YAML syntax: end of map flow not found"},
    {"SyntaxBadIndent", kModel + "duration: 1\n  gravity: 2\n", 3, "YAML syntax: illegal map value"},
    {"Empty", "", 0, "the scene is empty; it needs at least a 'model' key"},
    {"OnlyComments", "# nothing\n", 0, "the scene is empty; it needs at least a 'model' key"},
    {"TwoDocuments", kModel + "---\nduration: 1\n", 2, "a second YAML document begins here; the file must hold one"},
    {"RootNotAMap", "- a\n- b\n", 1, "the scene must be a map of keys (" + kSceneKeys + "), not a list"},
    {"MissingModel", "# scene\nduration: 2\n", 2, "missing key 'model' (the URDF file to simulate)"},
    {"EmptyModel", "model:\nduration: 2\n", 1, "'model' must be a file path, not empty"},
    // keys
    {"BaseNeitherFixedNorFloating", kModel + "base: loose\n", 2, "unknown base 'loose' in 'base' (known: fixed, floating)"},
    {"LoopsNotAPath", kModel + "loops: [a, b]\n", 2, "'loops' must be a file path (an Extended URDF loop sidecar), not a list"},
    {"UnknownKey", kModel + "duraton: 2\n", 2, "unknown key 'duraton' (known: " + kSceneKeys + ")"},
    {"UnknownSolverKey", kModel + "solver:\n  method: lp\n  tolerence: 1e-6\n", 4,
     "unknown key 'solver.tolerence' (known: " + kSolverKeys + ")"},
    {"DuplicateKey", kModel + "duration: 1\nduration: 2\n", 3, "duplicate key 'duration' (first at line 2)"},
    {"DuplicateNestedKey", kModel + "solver:\n  method: lp\n  method: mlp\n", 4,
     "duplicate key 'solver.method' (first at line 3)"},
    {"KeyNotAName", kModel + "solver:\n  [a, b]: 1\n", 3, "keys in 'solver' must be names, not a list"},
    // numbers
    {"DurationNotANumber", kModel + "duration: abc\n", 2, "'duration' must be a positive number, not 'abc'"},
    {"DurationZero", kModel + "duration: 0\n", 2, "'duration' must be a positive number, not '0'"},
    {"DurationNegative", kModel + "duration: -1\n", 2, "'duration' must be a positive number, not '-1'"},
    {"DurationInfinite", kModel + "duration: .inf\n", 2, "'duration' must be a positive number, not '.inf'"},
    {"DurationEmpty", "duration:\n" + kModel, 1, "'duration' must be a positive number, not empty"},
    {"DurationList", kModel + "duration: [1]\n", 2, "'duration' must be a positive number, not a list"},
    {"GravityTwoNumbers", kModel + "gravity: [0, 0]\n", 2, "'gravity' must be a list of 3 numbers, not a list"},
    {"GravityElement", kModel + "gravity:\n  - 0\n  - x\n  - 0\n", 4, "'gravity[1]' must be a number, not 'x'"},
    // effects
    {"UnknownEffect", kModel + "effects: [gravity, sprngs]\n", 2,
     "unknown effect 'sprngs' in 'effects[1]' (known: " + kEffects + ")"},
    {"EffectTwice", kModel + "effects:\n  - gravity\n  - gravity\n", 4,
     "effect 'gravity' is listed twice in 'effects'"},
    {"EffectsNotAList", kModel + "effects: gravity\n", 2, "'effects' must be a list of effect names, not 'gravity'"},
    {"EffectsEmptyValue", kModel + "effects:\n", 2, "'effects' must be a list of effect names, not empty"},
    // solver
    {"SolverNotAMap", kModel + "solver: lp\n", 2, "'solver' must be a map of solver settings, not 'lp'"},
    {"UnknownMethod", kModel + "solver: {method: foo}\n", 2,
     "unknown method 'foo' in 'solver.method' (known: mlp, lp, baumgarte, none)"},
    {"UnknownIntegrator", kModel + "solver:\n  integrator: rk5\n", 3,
     "unknown integrator 'rk5' in 'solver.integrator' (known: rk4, dopri5, abm, implicit)"},
    {"UnknownLinear", kModel + "solver:\n  linear: lu\n", 3,
     "unknown linear solver 'lu' in 'solver.linear' (known: kkt, kkt-simplicial, schur)"},
    {"ToleranceZero", kModel + "solver: {tolerance: 0}\n", 2, "'solver.tolerance' must be a positive number, not '0'"},
    {"StepNegative", kModel + "solver: {step: -1e-3}\n", 2, "'solver.step' must be a positive number, not '-1e-3'"},
    {"ProjectionToleranceZero", kModel + "solver: {projection_tolerance: 0.0}\n", 2,
     "'solver.projection_tolerance' must be a positive number, not '0.0'"},
    {"MaxStepNegative", kModel + "solver: {max_step: -1}\n", 2,
     "'solver.max_step' must be a non-negative number, not '-1'"},
    {"BaumgarteNegative", kModel + "solver: {baumgarte_alpha: -2}\n", 2,
     "'solver.baumgarte_alpha' must be a non-negative number, not '-2'"},
    {"IterationsNotInteger", kModel + "solver: {max_projection_iterations: 2.5}\n", 2,
     "'solver.max_projection_iterations' must be a positive integer, not '2.5'"},
    // loads
    {"LoadsNotAList", kModel + "loads: {joint: a}\n", 2, "'loads' must be a list of loads, not a map"},
    {"LoadEffortAndTable", kModel + "loads:\n  - {joint: a, effort: 1}\n  - {joint: b, effort: 1, table: [[0, 1]]}\n",
     4, "'loads[1]' has both 'effort' and 'table'; give one"},
    {"LoadNeitherEffortNorTable", kModel + "loads:\n  - joint: a\n", 3, "'loads[0]' needs an 'effort' or a 'table'"},
    {"LoadWithoutJoint", kModel + "loads:\n  - effort: 1\n", 3, "'loads[0]' needs a 'joint'"},
    {"LoadUnknownKey", kModel + "loads:\n  - {joint: a, force: 1}\n", 3,
     "unknown key 'loads[0].force' (known: joint, effort, table)"},
    {"LoadEffortNotANumber", kModel + "loads:\n  - {joint: a, effort: big}\n", 3,
     "'loads[0].effort' must be a number, not 'big'"},
    {"TableEmpty", kModel + "loads:\n  - {joint: a, table: []}\n", 3,
     "'loads[0].table' needs at least one row [t, effort]"},
    {"TableNotIncreasing",
     kModel + "loads:\n  - joint: a\n    table:\n      - [0, 0]\n      - [1, 2]\n      - [1, 3]\n", 7,
     "'loads[0].table[2]' has t = 1 after t = 1; times must increase strictly"},
    {"TableRowOfThree", kModel + "loads:\n  - joint: a\n    table:\n      - [0, 1, 2]\n", 5,
     "'loads[0].table[0]' must be a row [t, effort], not a list"},
    // initial
    {"HoldNotAList", kModel + "initial:\n  hold: crank\n", 3, "'initial.hold' must be a list of names, not 'crank'"},
    {"HoldItemNotAName", kModel + "initial:\n  hold: [{a: 1}]\n", 3, "'initial.hold[0]' must be a name, not a map"},
    {"InitialUnknownKey", kModel + "initial:\n  joint: {}\n", 3, "unknown key 'initial.joint' (known: joints, hold, velocity)"},
    {"InitialJointWithoutValues", kModel + "initial:\n  joints:\n    crank: {}\n", 4,
     "'initial.joints.crank' needs 'position' and/or 'velocity'"},
    {"InitialJointUnknownKey", kModel + "initial:\n  joints:\n    crank: {angle: 1}\n", 4,
     "unknown key 'initial.joints.crank.angle' (known: position, velocity)"},
    {"InitialPositionNotANumber", kModel + "initial:\n  joints:\n    crank:\n      position: up\n", 5,
     "'initial.joints.crank.position' must be a number, not 'up'"},
    // outputs
    {"EveryZero", kModel + "outputs: {every: 0}\n", 2, "'outputs.every' must be a positive number, not '0'"},
    {"BodiesNeitherAllNorList", kModel + "outputs: {bodies: some}\n", 2,
     "'outputs.bodies' must be 'all' or a list of names, not 'some'"},
    {"PointWithoutLink", kModel + "outputs:\n  points:\n    B0: {xyz: [0, 1, 0]}\n", 4,
     "'outputs.points.B0' needs a 'link'"},
    {"PointXyzTwoNumbers", kModel + "outputs:\n  points:\n    B0: {link: crank, xyz: [0, 1]}\n", 4,
     "'outputs.points.B0.xyz' must be a list of 3 numbers, not a list"},
    {"PointXyzElement", kModel + "outputs:\n  points:\n    B0:\n      link: crank\n      xyz: [0, a, 0]\n", 6,
     "'outputs.points.B0.xyz[1]' must be a number, not 'a'"},
    {"PointsNotAMap", kModel + "outputs:\n  points: [B0]\n", 3,
     "'outputs.points' must be a map of point names, not a list"},
    // render
    {"RenderEnabledNotABool", kModel + "render: {enabled: maybe}\n", 2,
     "'render.enabled' must be true or false, not 'maybe'"},
    {"RenderFlattenedTwice", kModel + "render:\n  camera.fov: 40\n  camera:\n    fov: 50\n", 5,
     "duplicate key 'render.camera.fov'"},
    // Every render setting is checked here, at its key's line (the renderer gets typed values).
    {"RenderUnknownKey", kModel + "render:\n  enabled: true\n  title: four bar\n", 4,
     "unknown key 'render.title' (known: enabled, fps, width, height, camera.mode, camera.position, camera.target, camera.fov, "
     "camera.link, camera.offset, camera.radius, camera.height, camera.period, overlay.time, overlay.channel, shadows, "
     "level_of_detail, ground, ground_height, samples, compression, up)"},
    {"RenderUnknownNestedKey", kModel + "render:\n  camera:\n    target:\n      z: 0.5\n", 5,
     "unknown key 'render.camera.target.z' (known: enabled, fps, width, height, camera.mode, camera.position, camera.target, "
     "camera.fov, camera.link, camera.offset, camera.radius, camera.height, camera.period, overlay.time, overlay.channel, "
     "shadows, level_of_detail, ground, ground_height, samples, compression, up)"},
    {"RenderFpsZero", kModel + "render:\n  fps: 0\n", 3, "'render.fps' must be a positive number, not '0'"},
    {"RenderWidthTooSmall", kModel + "render:\n  enabled: false\n  width: 8\n", 4,
     "'render.width' must be between 16 and 8192 pixels, not 8"},
    {"RenderHeightNotAnInteger", kModel + "render: {height: 480.5}\n", 2, "'render.height' must be a positive integer, not '480.5'"},
    {"RenderFovOutOfRange", kModel + "render:\n  camera: {fov: 180}\n", 3,
     "'render.camera.fov' must be between 1 and 179 degrees, not 180"},
    {"RenderUnknownCameraMode", kModel + "render:\n  camera.mode: chase\n", 3,
     "unknown camera mode 'chase' in 'render.camera.mode' (known: fixed, follow, orbit)"},
    {"RenderFollowWithoutLink", kModel + "render:\n  fps: 25\n  camera: {mode: follow}\n", 4,
     "render.camera.mode follow needs render.camera.link (the link the camera follows)"},
    {"RenderOrbitPeriodZero", kModel + "render:\n  camera: {mode: orbit, period: 0}\n", 3,
     "'render.camera.period' must be a positive number, not '0'"},
    {"RenderCompressionOutOfRange", kModel + "render:\n  compression: 10\n", 3,
     "'render.compression' must be a deflate level 0 .. 9, not '10'"},
    {"RenderSamplesZero", kModel + "render:\n  samples: 0\n", 3, "'render.samples' must be a positive integer, not '0'"},
    {"RenderUpZero", kModel + "render:\n  up: [0, 0, 0]\n", 3, "'render.up' must not be the zero vector"},
    {"RenderShadowsNotABool", kModel + "render:\n  shadows: sometimes\n", 3,
     "'render.shadows' must be true or false, not 'sometimes'"},
    // values shown on one line
    {"MultiLineValue", kModel + "duration: |\n  one\n  two\n", 2,
     "'duration' must be a positive number, not 'one\\ntwo\\n'"},
};

class SceneError : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(SceneError, IsOneLineAtTheOffendingKey) {
  const ErrorCase& c = GetParam();
  try {
    parse(c.yaml);
    FAIL() << "no error for:\n" << c.yaml;
  } catch (const InputError& e) {
    const std::string prefix = "t.yaml:" + std::to_string(c.line);
    EXPECT_EQ(std::string(e.what()), prefix + ": error: " + c.message);
    EXPECT_EQ(e.where().line, c.line);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
}

INSTANTIATE_TEST_SUITE_P(Scene, SceneError, ::testing::ValuesIn(kErrorCases),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Scene, LongValuesAreCutInMessages) {
  const std::string message = error_of(kModel + "duration: " + std::string(100, 'x') + "\n");
  EXPECT_EQ(message, "t.yaml:2: error: 'duration' must be a positive number, not '" + std::string(60, 'x') + "...'");
}

// ---------------------------------------------------------------------------------------------
// Overrides

TEST(SceneOverride, ChangesValues) {
  const std::string yaml =
      kModel + "duration: 10\nsolver:\n  method: mlp\n  tolerance: 1e-8\noutputs:\n  every: 0.01\n";
  const Scene s = parse(yaml, {"solver.tolerance=1e-6", "duration=2", "solver.method=lp", "outputs.every=0.05"});
  EXPECT_EQ(s.solver.tolerance, 1e-6);
  EXPECT_EQ(s.duration, 2.0);
  EXPECT_EQ(s.solver.method, Method::Lp);
  EXPECT_EQ(s.outputs.every, 0.05);
  EXPECT_EQ(s.solver.where.prefix(), "t.yaml:3") << "the section itself still comes from the file";
}

TEST(SceneOverride, LastOneWins) { EXPECT_EQ(parse(kModel, {"duration=2", "duration=3"}).duration, 3.0); }

TEST(SceneOverride, CreatesKnownKeysAndSections) {
  const Scene s =
      parse(kModel + "render: {enabled: true}\n",
            {"solver.step=1e-4", "gravity=[0, 0, -1.62]", "effects=[]", "initial.joints.crank.position=0.5",
             "initial.hold=[crank]", "outputs.points.P.link=crank", "render.camera.fov=30", "model=other.urdf"});
  EXPECT_EQ(s.solver.step, 1e-4);
  EXPECT_EQ(s.gravity, Vec3(0, 0, -1.62));
  ASSERT_TRUE(s.effects.has_value());
  EXPECT_TRUE(s.effects->empty());
  EXPECT_EQ(s.initial.at("crank").position, 0.5);
  EXPECT_EQ(s.hold, std::vector<std::string>{"crank"});
  ASSERT_EQ(s.outputs.points.size(), 1u);
  EXPECT_EQ(s.outputs.points[0].link, "crank");
  EXPECT_EQ(s.render.fov_deg, 30.0);
  EXPECT_EQ(s.model, "/scenes/other.urdf") << "relative to the scene file, like the file's own value";
  EXPECT_EQ(s.model_where.prefix(), "--set:0");
}

TEST(Scene, DriversTakeATableARampOrASine) {
  const Scene s = parse(kModel + "drivers:\n  a: {table: [[0, 0], [1, 0.5]]}\n  b: {ramp: {t0: 0.5, t1: 1.5, to: 0.02}}\n"
                                 "  c: {sine: {amplitude: 0.1, frequency_hz: 2, phase_deg: 90, offset: 1}}\n",
                        {"drivers.b.ramp.from=-0.01"});
  ASSERT_EQ(s.drivers.size(), 3u);
  EXPECT_EQ(s.drivers.at("a").kind, DriverSettings::Kind::Table);
  EXPECT_EQ(s.drivers.at("a").table.size(), 2u);
  EXPECT_EQ(s.drivers.at("a").where.prefix(), "t.yaml:3");
  const DriverSettings& b = s.drivers.at("b");
  EXPECT_EQ(b.kind, DriverSettings::Kind::Ramp);
  EXPECT_EQ(b.t0, 0.5);
  EXPECT_EQ(b.t1, 1.5);
  EXPECT_EQ(b.from, -0.01) << "from --set";
  EXPECT_EQ(b.to, 0.02);
  const DriverSettings& c = s.drivers.at("c");
  EXPECT_EQ(c.kind, DriverSettings::Kind::Sine);
  EXPECT_EQ(c.frequency_hz, 2.0);
  EXPECT_EQ(c.phase_deg, 90.0);
  EXPECT_EQ(c.offset, 1.0);
  // Errors at their line.
  EXPECT_EQ(error_of(kModel + "drivers:\n  a: {table: [[0, 0]], sine: {amplitude: 1, frequency_hz: 1}}\n"),
            "t.yaml:3: error: 'drivers.a' needs exactly one of 'table', 'ramp', 'sine'");
  EXPECT_EQ(error_of(kModel + "drivers:\n  a:\n    ramp: {t0: 1, t1: 1, to: 0}\n"), "t.yaml:4: error: 'drivers.a.ramp.t1' must be after t0");
  EXPECT_EQ(error_of(kModel + "drivers:\n  a: {sine: {amplitude: 1}}\n"), "t.yaml:3: error: 'drivers.a.sine' needs 'frequency_hz'");
  EXPECT_NE(error_of(kModel + "drivers:\n  a: {spline: 1}\n").find("unknown key 'drivers.a.spline'"), std::string::npos);
}

// The motion of each kind against its formula, rate and acceleration by central differences of
// the value (h = 1e-5: O(h²) ≈ 1e-10 relative), and right-continuous at corners with the left
// limit on request.
TEST(Scene, DriverProfilesAreConsistentInValueRateAndAcceleration) {
  DriverProfile ramp, sine, table;
  ramp.kind = DriverSettings::Kind::Ramp;
  ramp.shape.t0 = 1.0, ramp.shape.t1 = 3.0, ramp.shape.from = 0.2, ramp.shape.to = -0.4;
  sine.kind = DriverSettings::Kind::Sine;
  sine.shape.amplitude = 0.3, sine.shape.frequency_hz = 1.5, sine.shape.phase_deg = 30, sine.shape.offset = 0.1;
  table.table = {{1.0, 0.0}, {2.0, 1.0}, {4.0, 0.0}};
  const double h = 1e-5;
  for (const DriverProfile* p : {&ramp, &sine, &table})
    for (double t : {1.3, 1.7, 2.2, 2.9, 3.5}) {
      const DriverMotion m = p->at(t);
      EXPECT_NEAR(m.rate, (p->at(t + h).value - p->at(t - h).value) / (2 * h), 1e-7) << t;
      if (p != &table) {
        EXPECT_NEAR(m.accel, (p->at(t + h).rate - p->at(t - h).rate) / (2 * h), 1e-6) << t;
      }
    }
  EXPECT_NEAR(ramp.at(2.0).value, -0.1, 1e-15) << "half way";
  EXPECT_EQ(ramp.at(0.5).value, 0.2);
  EXPECT_EQ(ramp.at(5.0).value, -0.4);
  EXPECT_NEAR(ramp.at(1.0).accel, 0.5 * -0.6 * M_PI * M_PI / 4, 1e-15) << "at t0 the ramp's own acceleration";
  EXPECT_EQ(ramp.at(1.0, true).accel, 0.0) << "left of t0: at rest";
  EXPECT_EQ(ramp.at(3.0).accel, 0.0);
  EXPECT_NEAR(ramp.at(3.0, true).accel, -0.5 * -0.6 * M_PI * M_PI / 4, 1e-15);
  EXPECT_EQ(table.at(1.0).rate, 1.0) << "a table corner: the segment after it";
  EXPECT_EQ(table.at(1.0, true).rate, 0.0);
  EXPECT_EQ(table.at(2.0).rate, -0.5);
  EXPECT_EQ(table.at(2.0, true).rate, 1.0);
  EXPECT_EQ(table.at(4.0, true).rate, -0.5);
  EXPECT_EQ(table.at(4.0).rate, 0.0);
  EXPECT_EQ(ramp.corners(), (std::vector<double>{1.0, 3.0}));
  EXPECT_TRUE(sine.corners().empty());
}

TEST(SceneOverride, Errors) {
  const std::string yaml = kModel + "solver: {method: mlp}\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"solver.tol=1", "unknown key 'solver.tol' (known: " + kSolverKeys + ")"},
      {"solve.method=lp", "unknown key 'solve' (known: " + kSceneKeys + ")"},
      {"duration.x=1", "unknown key 'duration.x' ('duration' has no keys)"},
      {"solver.=1", "unknown key 'solver.' (known: " + kSolverKeys + ")"},
      {"duration", "'duration' is not of the form KEY=VALUE"},
      {"solver.tolerance=[1,", "the value of 'solver.tolerance': YAML syntax: end of sequence flow not found"},
      // overridden values are validated as usual, and reported at --set
      {"duration=abc", "'duration' must be a positive number, not 'abc'"},
      {"solver.method=foo", "unknown method 'foo' in 'solver.method' (known: mlp, lp, baumgarte, none)"},
      {"solver={method: lp, step: 0}", "'solver.step' must be a positive number, not '0'"},
      {"outputs.points.P.xyz=[1, 2, 3]", "'outputs.points.P' needs a 'link'"},
  };
  for (const auto& [override_text, message] : cases)
    EXPECT_EQ(error_of(yaml, {override_text}), "--set:0: error: " + message) << override_text;
  EXPECT_EQ(error_of(kModel + "solver: lp\n", {"solver.method=mlp"}),
            "--set:0: error: cannot set 'solver.method': 'solver' is not a map");
  // A problem of the file's own keys stays at its line.
  EXPECT_EQ(error_of(kModel + "duration: 1\nduration: 2\n", {"duration=3"}),
            "t.yaml:3: error: duplicate key 'duration' (first at line 2)");
}

// Found by tests/fuzz/fuzz_scene: yaml-cpp 0.7's LoadAll loops without end, allocating gigabytes,
// on a token that no node can begin with (`,a: b` hung `loopsim run`; so did a NUL in a comment).
// Each is now one line at its line: a second parse that makes no progress is the syntax error it
// is (parse/yaml_document.hpp), and no ASCII control but tab, LF and CR may appear (YAML 1.2 §5.1),
// comments and quoted scalars included.
TEST(SceneError, TokensYamlCppCannotConsumeAndControlCharactersAreOneLineErrors) {
  const std::string hang(",osed_loop8 [['closedloop_A', 'closedloop_B']]\ntype: ['3d']\nname_mot: ['omt1'\x0b\0\0\0ot2']\n", 87);
  const std::string msg = "is not allowed in YAML (YAML 1.2, section 5.1: only tab, line feed and carriage return)";
  const auto stuck = [](char c, int column) {
    return "YAML syntax: '" + std::string(1, c) + "' (column " + std::to_string(column) + ") cannot begin a value here";
  };
  EXPECT_EQ(error_of(hang), "t.yaml:3: error: the control character \\x0b " + msg) << "the whole text is checked first";
  EXPECT_EQ(error_of(hang.substr(0, hang.find('\n') + 1)), "t.yaml:1: error: " + stuck(',', 1));
  EXPECT_EQ(error_of(kModel + "# a comment with a NUL: " + std::string(1, '\0') + "\n"), "t.yaml:2: error: the control character \\x00 " + msg);
  EXPECT_EQ(error_of(kModel + "duration: '1\x01'\n"), "t.yaml:2: error: the control character \\x01 " + msg);
  EXPECT_EQ(error_of(kModel + "duration: 1\x7f\n"), "t.yaml:2: error: the control character \\x7f " + msg);
  EXPECT_EQ(error_of(kModel, {std::string("duration=[1\x01]")}),
            "--set:0: error: the value of 'duration': the control character \\x01 " + msg);
  // Tabs and CR LF line ends are fine.
  EXPECT_EQ(error_of(kModel + "duration:\t2\r\n"), "");
  EXPECT_EQ(error_of(",a: b\n"), "t.yaml:1: error: " + stuck(',', 1));
  EXPECT_EQ(error_of("# a comment\n\n  ,osed_: se']\n"), "t.yaml:3: error: " + stuck(',', 3));
  EXPECT_EQ(error_of(" a: b\n, d\n"), "t.yaml:2: error: " + stuck(',', 1));
  EXPECT_EQ(error_of(kModel + "]\n"), "t.yaml:2: error: YAML syntax: illegal flow end") << "yaml-cpp's own error";
  EXPECT_EQ(error_of(kModel, {"duration=,1"}), "--set:0: error: the value of 'duration': " + stuck(',', 1));
  // A second document, real or empty, is named at its start.
  EXPECT_EQ(error_of(kModel + "---\n,x\n"), "t.yaml:3: error: " + stuck(',', 1)) << "after a first document";
  EXPECT_EQ(error_of(kModel + "---\nduration: 1\n"), "t.yaml:2: error: a second YAML document begins here; the file must hold one");
  // A comma elsewhere is yaml-cpp's to judge (part of a scalar, a separator in a flow collection,
  // also at the start of a continuation line inside one, in quotes, in a comment).
  EXPECT_NE(error_of(kModel + "x,a: b\n").find("unknown key 'x,a'"), std::string::npos);
  EXPECT_EQ(error_of(kModel + "gravity: [0\n  , 0, -9.81]\n"), "");
  EXPECT_EQ(error_of(kModel + "# a comment\n# , and more\nduration: 2 # , here too\n"), "");
  EXPECT_EQ(error_of(kModel + "outputs: {points: {'a [b': {link: l, xyz: [0, 0, 0]}}\n  , every: 0.01}\n"), "");
}

}  // namespace
}  // namespace loopsim

// ---------------------------------------------------------------------------------------------
// model_overrides: read here, applied to a RobotSpec (model/model_overrides.hpp)

namespace loopsim {
namespace {

TEST(SceneModelOverrides, NestedDottedAndSetKeysInOrder) {
  const Scene s = parse(kModel +
                            "model_overrides:\n"
                            "  antiroll_bar:\n"
                            "    front_arb: {stiffness: 90000}\n"
                            "  tire.fl.vertical:\n"
                            "    stiffness: 3.0e5\n"
                            "  joint.knee.xyz: [0, 0.1, 0]\n",
                        {"model_overrides.spring_damper.f?_strut.free_length=0.6"});
  ASSERT_EQ(s.model_overrides.size(), 4u);
  const ModelOverride& bar = s.model_overrides[0];
  EXPECT_EQ(bar.key, "antiroll_bar.front_arb.stiffness");
  EXPECT_EQ(bar.element, "antiroll_bar");
  EXPECT_EQ(bar.name, "front_arb");
  EXPECT_EQ(bar.attribute, "stiffness");
  EXPECT_EQ(bar.values, std::vector<double>{90000});
  EXPECT_EQ(bar.where.prefix(), "t.yaml:4");
  EXPECT_EQ(s.model_overrides[1].attribute, "vertical.stiffness");  // a tyre's GROUP.ATTR
  EXPECT_EQ(s.model_overrides[1].text, "3.0e5");
  EXPECT_EQ(s.model_overrides[2].values, (std::vector<double>{0, 0.1, 0}));
  EXPECT_EQ(s.model_overrides[3].name, "f?_strut");
  EXPECT_EQ(s.model_overrides[3].where.prefix(), "--set:0");
}

TEST(SceneModelOverrides, ApplyMatchesGlobsAndALaterOneWins) {
  RobotSpec spec;
  for (const char* n : {"fl_strut", "fr_strut", "rl_spring"}) {
    SpringDamperSpec sd;
    sd.name = n;
    sd.stiffness = 1000;
    spec.spring_dampers.push_back(sd);
  }
  TireSpec t;
  t.name = "fl";
  t.groups["vertical"]["stiffness"] = 2e5;
  spec.tires.push_back(t);
  const Scene s = parse(kModel, {"model_overrides.spring_damper.f?_strut.stiffness=2000", "model_overrides.spring_damper.fl_strut.stiffness=3000",
                                 "model_overrides.tire.fl.vertical.stiffness=3e5"});
  const auto applied = apply_model_overrides(s.model_overrides, spec);
  EXPECT_EQ(spec.spring_dampers[0].stiffness, 3000);  // the later override
  EXPECT_EQ(spec.spring_dampers[1].stiffness, 2000);
  EXPECT_EQ(spec.spring_dampers[2].stiffness, 1000);  // not matched
  EXPECT_EQ(spec.tires[0].groups["vertical"]["stiffness"], 3e5);
  ASSERT_EQ(applied.size(), 3u);
  EXPECT_EQ(applied[0].names, (std::vector<std::string>{"fl_strut", "fr_strut"}));
  EXPECT_EQ(applied[1].previous, (std::vector<std::vector<double>>{{2000}}));  // what the first one left
}

TEST(SceneModelOverrides, KindsAttributesAndValuesAreCheckedAtTheirLine) {
  EXPECT_EQ(error_of(kModel + "model_overrides:\n  bar: {x: {stiffness: 1}}\n"),
            "t.yaml:3: error: unknown model element kind 'bar' in 'model_overrides.bar' (known: link, joint, loop, spring_damper, bump_stop, "
            "antiroll_bar, tire, joint_spring)");
  EXPECT_EQ(error_of(kModel + "model_overrides:\n  bump_stop:\n    fl: {stiffnes: 1}\n"),
            "t.yaml:4: error: unknown attribute 'stiffnes' of bump_stop in 'model_overrides.bump_stop.fl.stiffnes' (known: stiffness, min_length, "
            "max_length, predecessor_xyz, successor_xyz)");
  EXPECT_EQ(error_of(kModel + "model_overrides:\n  link.arm.mass: [1, 2]\n"), "t.yaml:3: error: 'model_overrides.link.arm.mass' must be a number, not a list");
  EXPECT_EQ(error_of(kModel + "model_overrides:\n  link.arm.mass: {value: 2}\n"), "t.yaml:3: error: 'model_overrides.link.arm.mass' must be a value, not a map");
  EXPECT_EQ(error_of(kModel + "model_overrides:\n  link..mass: 2\n"), "t.yaml:3: error: an empty name in 'model_overrides.link..mass'");
}

}  // namespace
}  // namespace loopsim

namespace loopsim {
namespace {

// The solver's names are parsed into types once, where the scene is read: each name maps to one
// value and back, the lists are the ones the error messages give, and another name is refused.
TEST(SolverSettingsNames, EveryNameMapsToOneValueAndBack) {
  EXPECT_EQ(method_names(), (std::vector<std::string>{"mlp", "lp", "baumgarte", "none"}));
  EXPECT_EQ(integrator_names(), (std::vector<std::string>{"rk4", "dopri5", "abm", "implicit"}));
  EXPECT_EQ(linear_solver_names(), (std::vector<std::string>{"kkt", "kkt-simplicial", "schur"}));
  for (const auto& n : method_names()) EXPECT_EQ(to_string(*method_from_name(n)), n);
  for (const auto& n : integrator_names()) EXPECT_EQ(to_string(*integrator_from_name(n)), n);
  for (const auto& n : linear_solver_names()) EXPECT_EQ(to_string(*linear_solver_from_name(n)), n);
  EXPECT_FALSE(method_from_name("MLP"));
  EXPECT_FALSE(integrator_from_name("rk5"));
  EXPECT_FALSE(linear_solver_from_name("augmented"));
  EXPECT_TRUE(is_fixed_step(IntegratorKind::Rk4) && is_fixed_step(IntegratorKind::Implicit));
  EXPECT_FALSE(is_fixed_step(IntegratorKind::Dopri5) || is_fixed_step(IntegratorKind::Abm));
}

}  // namespace
}  // namespace loopsim
