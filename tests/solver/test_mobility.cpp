// Assembly from far and singular poses, and the numerical DOF against known mobilities.
#include <gtest/gtest.h>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/assembly.hpp"
#include "solver/mobility.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

Model load(const std::string& path) {
  Diagnostics d;
  return load_model(path, {}, d);
}

double residual(const Model& m, const VecX& q) {
  ConstraintWorkspace ws(m);
  VecX phi;
  evaluate_constraints(m, q, ws, phi, nullptr);
  return phi.cwiseAbs().maxCoeff();
}

TEST(Assembly, ClosesTheExampleFourBarFromAFarGuess) {
  const Model m = load(test::models("examples/four_bar.urdf"));
  VecX q = forward_kinematics(m, {{"crank_pivot", 0.7}, {"crank_coupler", -0.4}, {"rocker_pivot", 0.3}});
  ASSERT_GT(residual(m, q), 0.5);
  const AssemblyResult r = assemble_positions(m, q);
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.residual, 1e-12);
  EXPECT_LE(residual(m, q), 1e-12);
}

TEST(Assembly, ReportsTheWorstRowWhenTheLoopCannotClose) {
  // A distance loop longer than the mechanism can ever stretch: 10 m between points at most 2 m apart.
  const std::string xml = test::robot(
      "  <link name=\"base\"/>\n" + test::massive_link("a") +
      R"(  <joint name="ja" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <loop name="rope" type="distance"><predecessor link="a"><origin xyz="1 0 0"/></predecessor><successor link="base"/><length value="10"/></loop>
)");
  const Model m = test::build(xml);
  VecX q = forward_kinematics(m);
  const AssemblyResult r = assemble_positions(m, q);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(m.row_labels[r.worst_row], "loop 'rope' row 'distance'");
  try {
    analyze_mobility(m);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be assembled"), std::string::npos);
    EXPECT_EQ(e.where().line, test::line_of(xml, "name=\"rope\""));
  }
}

TEST(Mobility, ExampleFourBarHasOneDofAndThreeRedundantLoopRows) {
  const MobilityReport r = analyze_mobility(load(test::models("examples/four_bar.urdf")));
  EXPECT_EQ(r.dof_grubler, -2);
  EXPECT_EQ(r.dof_rank, 1);
  EXPECT_FALSE(r.singular_at_zero);
  EXPECT_TRUE(r.closed_at_zero);
  EXPECT_EQ(r.redundant_rows.size(), 3u);
}

TEST(Mobility, SpatialSliderCrankHasOneDofAndNoRedundantRows) {
  const MobilityReport r = analyze_mobility(load(test::models("examples/spatial_slider_crank.urdf")));
  EXPECT_EQ(r.dof_grubler, 1);
  EXPECT_EQ(r.dof_rank, 1);
  EXPECT_TRUE(r.redundant_rows.empty());
  EXPECT_TRUE(r.closed_at_zero);
}

TEST(Mobility, RedundantCountAgreesWithTheRank) {
  for (const char* f : {"examples/four_bar.urdf", "examples/spatial_slider_crank.urdf"}) {
    const Model m = load(test::models(f));
    const MobilityReport r = analyze_mobility(m);
    EXPECT_EQ(static_cast<int>(r.redundant_rows.size()), r.ncn - r.rank) << f;
  }
}

// The real files of other projects, with their published mobilities (../shared/external-urdf).
struct External {
  const char* file;
  int dof;
  bool singular_at_zero;
  bool closed_at_zero;
};

void PrintTo(const External& e, std::ostream* os) { *os << e.file; }

class ExternalUrdf : public ::testing::TestWithParam<External> {};

TEST_P(ExternalUrdf, LoadsAndHasItsMobility) {
  LOOPSIM_REQUIRE_SHARED("external-urdf");
  const External& e = GetParam();
  const Model m = load(test::shared_dir() + "/external-urdf/" + e.file);
  const MobilityReport r = analyze_mobility(m);
  EXPECT_EQ(r.dof_rank, e.dof);
  EXPECT_EQ(r.singular_at_zero, e.singular_at_zero);
  EXPECT_EQ(r.closed_at_zero, e.closed_at_zero);
  // Planar loops written in 3D: the loop's out-of-plane rows (point.z or point.y, and the two axis
  // rows) are the redundant ones.
  EXPECT_EQ(static_cast<int>(r.redundant_rows.size()), r.ncn - r.rank);
  EXPECT_EQ(r.redundant_rows.size(), 3u);
  for (int row : r.redundant_rows) EXPECT_TRUE(m.joints[m.row_owner_joint[row]].is_loop) << m.row_labels[row];
  EXPECT_LE(residual(m, r.q_zero), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Shared, ExternalUrdf,
                         ::testing::Values(External{"grbda_four_bar_loop.urdf", 1, true, true},
                                           External{"grbda_six_bar.urdf", 3, false, false},
                                           External{"grbda_planar_leg_linkage.urdf", 2, true, true},
                                           External{"drake_four_bar_loop_joint.urdf", 1, false, false}),
                         [](const auto& info) {
                           std::string n = info.param.file;
                           return n.substr(0, n.find('.'));
                         });

}  // namespace
}  // namespace loopsim
