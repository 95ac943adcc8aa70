// `loopsim check` end to end: the report, its JSON keys, and the exit codes of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include "test_util.hpp"

namespace loopsim {
namespace {

using test::CliRun;
using test::run_cli;

TEST(Check, PrintsTheTableOneReport) {
  const CliRun r = run_cli("check " + test::models("examples/four_bar.urdf"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("3 bodies"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ngc = 3 x 6 = 18"), std::string::npos);
  EXPECT_NE(r.out.find("revolute joints (1 loop)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("4 x 5 = 20"), std::string::npos);
  EXPECT_NE(r.out.find("ncn = 20"), std::string::npos);
  EXPECT_NE(r.out.find("D.O.F. (Gruebler) = 18 - 20 = -2"), std::string::npos);
  EXPECT_NE(r.out.find("D.O.F. (rank of Phi_q) = 18 - 17 = 1"), std::string::npos);
  EXPECT_NE(r.out.find("loop 'coupler_rocker' row 'point.z'"), std::string::npos);
}

TEST(Check, JsonHasTheStableKeys) {
  const CliRun r = run_cli("check --json " + test::models("examples/spatial_slider_crank.urdf"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"bodies", "ngc", "ncn", "dof_grubler", "dof_rank", "singular_at_zero", "constraints_by_type", "redundant"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["bodies"], 3);
  EXPECT_EQ(j["ncn"], 17);
  EXPECT_EQ(j["dof_rank"], 1);
  EXPECT_EQ(j["constraints_by_type"]["universal"]["rows"], 4);
  EXPECT_TRUE(j["redundant"].empty());
}

TEST(Check, ExternalFilesReportTheirMobility) {
  LOOPSIM_REQUIRE_SHARED("external-urdf");
  const std::pair<const char*, int> files[] = {{"grbda_four_bar_loop.urdf", 1}, {"grbda_six_bar.urdf", 3},
                                               {"grbda_planar_leg_linkage.urdf", 2}, {"drake_four_bar_loop_joint.urdf", 1}};
  for (const auto& [file, dof] : files) {
    const CliRun r = run_cli("check --json " + test::shared_dir() + "/external-urdf/" + file);
    ASSERT_EQ(r.status, 0) << file << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["dof_rank"], dof) << file;
    ASSERT_EQ(j["redundant"].size(), 3u) << file;
    EXPECT_TRUE(j["redundant"][0].contains("joint"));
    EXPECT_TRUE(j["redundant"][0].contains("equation"));
  }
  const CliRun four = run_cli("check --json " + test::shared_dir() + "/external-urdf/grbda_four_bar_loop.urdf");
  EXPECT_TRUE(nlohmann::json::parse(four.out)["singular_at_zero"].get<bool>());
}

TEST(Check, BadInputIsOneLineExitTwoAndNoOutput) {
  const auto path = std::filesystem::temp_directory_path() / "loopsim_bad_input.urdf";
  std::ofstream(path) << "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n  <link name=\"a\"/>\n"
                         "  <link name=\"b\"/>\n  <joint name=\"j\" type=\"revolve\"><parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>\n";
  const CliRun r = run_cli("check " + path.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(r.err, path.string() + ":5: error: joint 'j' has unknown type 'revolve' (URDF joints are revolute, continuous, prismatic, fixed, floating or planar)\n");
  std::filesystem::remove(path);
}

TEST(Check, MissingFileAndStrictMode) {
  const CliRun missing = run_cli("check /nonexistent/model.urdf");
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(missing.err, "/nonexistent/model.urdf:0: error: no such file\n");

  const auto path = std::filesystem::temp_directory_path() / "loopsim_strict.urdf";
  std::ofstream(path) << "<?xml version=\"1.0\"?>\n<robot name=\"t\">\n  <link name=\"a\"><sensor/></link>\n</robot>\n";
  const CliRun lenient = run_cli("check " + path.string());
  EXPECT_EQ(lenient.status, 0);
  EXPECT_NE(lenient.err.find(":3: warning: unknown element <sensor> in <link> is ignored"), std::string::npos) << lenient.err;
  const CliRun strict = run_cli("check --strict " + path.string());
  EXPECT_EQ(strict.status, 2);
  EXPECT_TRUE(strict.out.empty());
  EXPECT_NE(strict.err.find(":3: error: unknown element <sensor>"), std::string::npos) << strict.err;
  std::filesystem::remove(path);
}

// --pose JOINT=VALUE starts assembly from given tree joint values: the four-bar from a crank angle
// of 0.3 rad (its loops open by 0.34 m there) assembles to the same DOF and says where it started;
// a name that is not a tree joint, or a value that is not a number, is one line at --pose.
TEST(Check, PoseStartsAssemblyFromGivenJointValues) {
  const std::string model = test::models("benchmarks/four_bar_2.urdf");
  const CliRun ok = run_cli("check " + model + " --pose A0=0.3");
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_NE(ok.out.find("D.O.F. (rank of Phi_q) = 30 - 29 = 1"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("the given (--pose) pose violates the loops by"), std::string::npos) << ok.out;
  for (const char* bad : {"Q=0.3", "A0=abc", "A0", "A0=nan"}) {
    const CliRun r = run_cli("check " + model + " --pose " + bad);
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_TRUE(r.out.empty()) << bad << ": " << r.out;
    EXPECT_EQ(r.err.rfind("--pose:0: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
}  // namespace loopsim

namespace loopsim {
namespace {

// `loopsim kc`: the rig's files on the rear axle of the vehicle, and a bad option as one line.
TEST(KcCli, WritesACsvPerEventThePlotAndTheFigures) {
  const std::filesystem::path dir = test::fresh_dir("kc_cli");
  const CliRun r = run_cli("kc " + test::models("vehicle/vehicle_18.urdf") + " --axle rear --events parallel,roll --points 5 --out " +
                           dir.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("roll_stiffness_N_m_per_rad"), std::string::npos) << r.out;
  const std::string csv = test::read_text(dir / "kc_rear_parallel.csv");
  EXPECT_EQ(csv.substr(0, csv.find(',')), "travel_m");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6) << "a header and 5 points";
  EXPECT_TRUE(std::filesystem::exists(dir / "kc_rear_roll.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "kc_rear_steer.csv")) << "not asked for";
  EXPECT_GT(std::filesystem::file_size(dir / "kc_rear.png"), 1000u);
  const auto j = nlohmann::json::parse(test::read_text(dir / "kc_rear.json"));
  EXPECT_NEAR(j["figures"]["roll_centre_height_m"]["value"].get<double>(), 0.033, 0.5e-3);  // as in tests/vehicle/test_kc.cpp
  const CliRun bad = run_cli("kc " + test::models("vehicle/vehicle_18.urdf") + " --axle middle");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err, "--axle:0: error: the axle is 'front' or 'rear', not 'middle'\n");
  EXPECT_TRUE(bad.out.empty());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace loopsim
