// Closed-loop files in other projects' spellings, end to end: `check` names the spelling each loop
// came from and the base, an unread sidecar is a warning (an error with --strict), and `run`
// simulates them on the constraint manifold.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;
using test::CliRun;
using test::run_cli;

// A crank-rocker whose loop is closed by `closure` (frames as in tests/parse/test_closures.cpp).
std::string four_bar(const std::string& closure, const std::string& extra_links = "") {
  return test::robot("  <link name=\"ground\"/>\n" + test::massive_link("crank") + test::massive_link("coupler") +
                     test::massive_link("rocker") + extra_links +
                     "  <joint name=\"j1\" type=\"continuous\"><parent link=\"ground\"/><child link=\"crank\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"j2\" type=\"continuous\"><parent link=\"crank\"/><child link=\"coupler\"/><origin xyz=\"0 1 0\"/><axis xyz=\"0 0 1\"/></joint>\n"
                     "  <joint name=\"j3\" type=\"continuous\"><parent link=\"ground\"/><child link=\"rocker\"/><origin xyz=\"3 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n" +
                     closure);
}

const std::string kGazeboClosure = R"(  <gazebo>
    <joint name="close" type="revolute"><parent>coupler</parent><child>rocker</child>
      <pose>0 4 0 0 0 0</pose><axis><xyz>0 0 1</xyz></axis></joint>
  </gazebo>
)";

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}

TEST(CheckClosures, NamesTheSpellingOfEachLoopAndTheBase) {
  const fs::path dir = test::fresh_dir("check_gazebo");
  const fs::path urdf = write(dir, "gz.urdf", four_bar(kGazeboClosure));
  const CliRun r = run_cli("check " + urdf.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("loop 'close' (revolute)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("<gazebo><joint> (Gazebo/SDF), " + urdf.string() + ":" + std::to_string(test::line_of(four_bar(kGazeboClosure), "name=\"close\""))),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Base: fixed (root link 'ground' welded to the ground"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("D.O.F. (rank of Phi_q) = 18 - 17 = 1"), std::string::npos) << r.out;
  const CliRun j = run_cli("check --json " + urdf.string());
  const auto report = nlohmann::json::parse(j.out);
  ASSERT_EQ(report["loops"].size(), 1u);
  EXPECT_EQ(report["loops"][0]["spelling"], "gazebo joint");
  EXPECT_EQ(report["base"], "fixed");
  fs::remove_all(dir);
}

TEST(CheckClosures, FloatingBaseAddsSixDof) {
  const CliRun fixed = run_cli("check --json " + test::models("examples/pendulum.urdf"));
  const CliRun floating = run_cli("check --json --floating-base " + test::models("examples/pendulum.urdf"));
  ASSERT_EQ(floating.status, 0) << floating.err;
  const auto a = nlohmann::json::parse(fixed.out), b = nlohmann::json::parse(floating.out);
  EXPECT_EQ(b["dof_rank"].get<int>(), a["dof_rank"].get<int>() + 6);
  EXPECT_EQ(b["base"], "floating");
  const CliRun text = run_cli("check --floating-base " + test::models("examples/pendulum.urdf"));
  EXPECT_NE(text.out.find("Base: floating (root link"), std::string::npos) << text.out;
  EXPECT_NE(run_cli("check --floating-base --fixed-base " + test::models("examples/pendulum.urdf")).status, 0);  // one or the other
}

TEST(CheckClosures, SidecarBesideTheUrdfWarnsUntilGiven) {
  const fs::path dir = test::fresh_dir("check_sidecar");
  const fs::path urdf = write(dir, "robot.urdf", four_bar(
      "  <joint name=\"fa\" type=\"fixed\"><parent link=\"coupler\"/><child link=\"A\"/><origin xyz=\"3 3 0\"/></joint>\n"
      "  <joint name=\"fb\" type=\"fixed\"><parent link=\"rocker\"/><child link=\"B\"/><origin xyz=\"0 4 0\"/></joint>\n",
      "  <link name=\"A\"/>\n  <link name=\"B\"/>\n"));
  const fs::path yaml = write(dir, "robot.yaml", "closed_loop: [['A', 'B']]\ntype: ['3d']\nname_mot: ['j1']\n");
  const CliRun unread = run_cli("check --json " + urdf.string());
  ASSERT_EQ(unread.status, 0) << unread.err;
  EXPECT_EQ(unread.err, yaml.string() + ":1: warning: 'robot.yaml' beside robot.urdf has closed_loop keys (an Extended URDF loop sidecar) and was not given: "
                                        "its loops are not read; pass it with --loops " + yaml.string() + " (check) or the scene key 'loops'\n");
  EXPECT_EQ(nlohmann::json::parse(unread.out)["dof_rank"], 3);  // the open tree, and said so
  const CliRun strict = run_cli("check --strict " + urdf.string());
  EXPECT_EQ(strict.status, 2);
  EXPECT_TRUE(strict.out.empty());
  EXPECT_NE(strict.err.find(":1: error: 'robot.yaml' beside robot.urdf has closed_loop keys"), std::string::npos) << strict.err;
  const CliRun read = run_cli("check --strict --loops " + yaml.string() + " " + urdf.string());
  ASSERT_EQ(read.status, 0) << read.err;
  EXPECT_NE(read.out.find("closed_loop in the Extended URDF sidecar, " + yaml.string() + ":1"), std::string::npos) << read.out;
  EXPECT_NE(read.out.find("D.O.F. (rank of Phi_q) = 18 - 17 = 1"), std::string::npos) << read.out;
  fs::remove_all(dir);
}

TEST(RunClosures, EachSpellingRunsOnTheManifold) {
  const std::pair<std::string, std::string> files[] = {
      {"gazebo", four_bar(kGazeboClosure)},
      {"urdfdom", four_bar(R"(  <constraint name="close" type="revolute"><parent link="coupler"/><parent_origin xyz="3 3 0"/>
    <parent_axis xyz="0 0 1"/><child link="rocker"/><child_origin xyz="0 4 0"/></constraint>
)")},
      {"second_parent", four_bar("  <joint name=\"tip\" type=\"fixed\"><parent link=\"rocker\"/><child link=\"rocker_tip\"/><origin xyz=\"0 4 0\"/></joint>\n"
                                 "  <joint name=\"close\" type=\"continuous\"><parent link=\"coupler\"/><child link=\"rocker_tip\"/><origin xyz=\"3 3 0\"/><axis xyz=\"0 0 1\"/></joint>\n",
                                 "  <link name=\"rocker_tip\"/>\n")}};
  for (const auto& [name, xml] : files) {
    SCOPED_TRACE(name);
    const fs::path dir = test::fresh_dir("run_" + name);
    write(dir, "gz.urdf", xml);
    const fs::path scene = write(dir, "gz_scene.yaml",
                                 "model: gz.urdf\nduration: 1.0\ngravity: [0, -9.81, 0]\neffects: [gravity]\n"
                                 "solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-8, projection_tolerance: 1.0e-10}\n"
                                 "outputs: {every: 0.1, joints: all}\n");
    const CliRun r = run_cli("run " + scene.string() + " --out " + (dir / "out").string() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto s = nlohmann::json::parse(test::read_text(dir / "out" / "summary.json"));
    EXPECT_EQ(s["status"], "ok");
    EXPECT_EQ(s["dof"], 1);
    // π after every projection is below the scene's projection tolerance (plus the rounding floor
    // of a few 1e-16 m over 20 rows, far below it).
    EXPECT_LE(s["max_position_violation"].get<double>(), 1e-10);
    EXPECT_LE(s["max_velocity_violation"].get<double>(), 1e-10);
    fs::remove_all(dir);
  }
}

TEST(RunClosures, SceneLoopsKeyAndFloatingBase) {
  const fs::path dir = test::fresh_dir("run_sidecar");
  write(dir, "robot.urdf", four_bar(
      "  <joint name=\"fa\" type=\"fixed\"><parent link=\"coupler\"/><child link=\"A\"/><origin xyz=\"3 3 0\"/></joint>\n"
      "  <joint name=\"fb\" type=\"fixed\"><parent link=\"rocker\"/><child link=\"B\"/><origin xyz=\"0 4 0\"/></joint>\n",
      "  <link name=\"A\"/>\n  <link name=\"B\"/>\n"));
  write(dir, "loops.yaml", "closed_loop: [['A', 'B']]\ntype: ['3d']\n");
  const std::string common = "model: robot.urdf\nloops: loops.yaml\nduration: 0.2\ngravity: [0, -9.81, 0]\neffects: [gravity]\n"
                             "outputs: {every: 0.1, joints: all}\n";
  const fs::path scene = write(dir, "s.yaml", common);
  const CliRun r = run_cli("run " + scene.string() + " --out " + (dir / "a").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // the sidecar was given: no warning
  const auto a = nlohmann::json::parse(test::read_text(dir / "a" / "summary.json"));
  EXPECT_EQ(a["dof"], 1);
  EXPECT_LE(a["max_position_violation"].get<double>(), 1e-10);
  const fs::path free = write(dir, "f.yaml", common + "base: floating\n");
  const CliRun f = run_cli("run " + free.string() + " --out " + (dir / "b").string() + " --quiet");
  ASSERT_EQ(f.status, 0) << f.err;
  // A world link and the file's root 'ground' (massless: given the mass floor, with a warning).
  EXPECT_NE(f.err.find("link 'ground' moves (joint 'floating_base') but has zero mass: given"), std::string::npos) << f.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_text(dir / "b" / "summary.json"))["dof"], 7);
  fs::remove_all(dir);
}

// The example five-bar in the Extended URDF layout (models/examples/five_bar/): two DOF with its
// sidecar, the open tree's four (and a warning) without it; its scene conserves energy.
TEST(RunClosures, ExtendedUrdfFiveBarExample) {
  const std::string urdf = test::models("examples/five_bar/robot.urdf"), yaml = test::models("examples/five_bar/robot.yaml");
  const CliRun with = run_cli("check --json --strict --loops " + yaml + " " + urdf);
  ASSERT_EQ(with.status, 0) << with.err;
  EXPECT_EQ(nlohmann::json::parse(with.out)["dof_rank"], 2);
  const CliRun without = run_cli("check --json " + urdf);
  EXPECT_EQ(nlohmann::json::parse(without.out)["dof_rank"], 4);
  EXPECT_NE(without.err.find("robot.yaml:1: warning: 'robot.yaml' beside robot.urdf has closed_loop keys"), std::string::npos) << without.err;
  const fs::path dir = test::fresh_dir("run_five_bar");
  const CliRun r = run_cli("run " + test::models("examples/five_bar.yaml") + " --out " + dir.string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto s = nlohmann::json::parse(test::read_text(dir / "summary.json"));
  EXPECT_EQ(s["dof"], 2);
  EXPECT_LE(s["max_position_violation"].get<double>(), 1e-10);
  // Gravity only: the energy moves by the integrator's error (dopri5 at 1e-8 over ~150 steps:
  // ~1e-6 J of 27 J); a loop frame in the wrong place would exchange O(1) J with the closure.
  EXPECT_LT(s["max_energy_drift"].get<double>(), 1e-4);
  fs::remove_all(dir);
}

TEST(RunClosures, MissingMeshIsAWarningWithoutRendering) {
  const fs::path dir = test::fresh_dir("run_nomesh");
  write(dir, "m.urdf", test::robot("  <link name=\"base\"/>\n  <link name=\"arm\"><inertial><mass value=\"1\"/>"
                                   "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>\n"
                                   "<visual><geometry><mesh filename=\"meshes/never_published.stl\"/></geometry></visual></link>\n"
                                   "  <joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"0 1 0\"/></joint>\n"));
  const fs::path scene = write(dir, "s.yaml", "model: m.urdf\nduration: 0.1\neffects: [gravity]\noutputs: {every: 0.1, joints: all}\n");
  const CliRun r = run_cli("run " + scene.string() + " --out " + (dir / "o").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find(":5: warning: link 'arm': mesh file 'meshes/never_published.stl' does not exist"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
