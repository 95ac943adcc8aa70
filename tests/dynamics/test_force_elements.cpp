// The vehicle force elements against finite differences and closed forms: bump stops, anti-roll
// bars and springs (Q = −∂V/∂x along every increment coordinate), the degressive damper law, the
// rheonomic driver rows (Φ, Φ_q, ν, γ), the tyre contact geometry and forces, the static
// equilibrium solve and static_effects().
//
// Finite-difference budgets: central differences with step h have truncation h²/6·|f'''| and
// rounding ≈ ε·|f|/h (ε = 2.2e-16). Each tolerance below states its own numbers; the measured
// worst errors are printed ("[measured] ...") so they can be quoted.
#include <gtest/gtest.h>

#include <random>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "dynamics/body_points.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_elements.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/equilibrium.hpp"
#include "solver/perturbation.hpp"
#include "common/numerics.hpp"
#include "test_util.hpp"
#include "vehicle/tires.hpp"
#include "vehicle/vehicle_control.hpp"

namespace loopsim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Mat3 random_rotation(Perturbation& rng) {
  const Vec3 v(rng.uniform(), rng.uniform(), rng.uniform());
  return Eigen::AngleAxisd(3.0 * v.norm(), v.normalized()).toRotationMatrix();
}
Vec3 random_unit(Perturbation& rng) { return Vec3(rng.uniform(), rng.uniform(), rng.uniform()).normalized(); }

// A link with mass whose inertial frame is offset and turned from the link frame, so that body
// frames (at the COM, inertial axes) differ from link frames and every X_BL is exercised.
std::string offset_link(const std::string& name, const std::string& xyz = "0.05 -0.03 0.02",
                        const std::string& rpy = "0.3 -0.2 0.4", double mass = 2.0) {
  return "  <link name=\"" + name + "\"><inertial><origin xyz=\"" + xyz + "\" rpy=\"" + rpy + "\"/><mass value=\"" +
         std::to_string(mass) +
         "\"/><inertia ixx=\"0.2\" ixy=\"0\" ixz=\"0\" iyy=\"0.3\" iyz=\"0\" izz=\"0.4\"/></inertial></link>\n";
}

std::string floating(const std::string& child, const std::string& parent = "world") {
  return "  <joint name=\"free_" + child + "\" type=\"floating\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/></joint>\n";
}

Scene scene_with(std::vector<std::string> effects) {
  Scene s;
  s.file = s.name = "test";
  s.effects = std::move(effects);
  s.gravity = Vec3::Zero();
  return s;
}

// Q of `effects` at (q, v) minus the gyroscopic terms generalized_forces always adds (zero at
// v = 0, but subtracted anyway so the same helper serves v ≠ 0).
VecX element_forces(const Model& m, const Effects& e, const VecX& q, const VecX& v) {
  VecX Q, Q0;
  const VecX z = VecX::Zero(e.aux_size());
  generalized_forces(m, e, 0.0, q, v, z, Q);
  generalized_forces(m, Effects{}, 0.0, q, v, VecX(), Q0);
  return Q - Q0;
}

struct FdReport {
  double max_error = 0.0, max_q = 0.0, potential = 0.0, max_ratio = 0.0;  // ratio: error / tolerance
  void merge(const FdReport& r) {
    max_error = std::max(max_error, r.max_error);
    max_q = std::max(max_q, r.max_q);
    potential = std::max(potential, r.potential);
    max_ratio = std::max(max_ratio, r.max_ratio);
  }
};

// Q (v = 0, only the element's effect) against −∂V/∂x_i by central differences along every
// increment coordinate (apply_increment with ±h e_i), h = 1e-6. Truncation h²/6·|V'''| with
// V''' ≲ k·O(1) (k ≤ 5e3 N/m, O(1) m geometry) is ≲ 1e-9. Rounding: V itself carries ε·|V|, and
// the lengths it is made of carry ε·|x| (poses within 2 m of the origin), i.e. ε·2|Q| in V; over
// 2h that is (ε/h)·(|V| + 2|Q|) ≈ 2.2e-10·(|V| + 2|Q|). The bound is 20× that plus 1e-8 (≥ 10×
// the truncation); a wrong term would be O(|Q|) ≥ 10 N here, ~1e4 times the bound.
FdReport expect_force_is_minus_gradient(const Model& m, const Effects& e, const VecX& q) {
  FdReport r;
  const VecX v0 = VecX::Zero(m.ngc());
  const VecX Q = element_forces(m, e, q, v0);
  r.potential = potential_energy(m, e, q);
  r.max_q = Q.cwiseAbs().maxCoeff();
  const double h = 1e-6, eps = std::numeric_limits<double>::epsilon();
  const double tol = 20 * eps / h * (std::abs(r.potential) + 2 * r.max_q) + 1e-8;
  for (int i = 0; i < m.ngc(); ++i) {
    VecX dq = VecX::Zero(m.ngc());
    dq(i) = h;
    VecX qp = q, qm = q;
    apply_increment(qp, dq);
    apply_increment(qm, -dq);
    const double fd = -(potential_energy(m, e, qp) - potential_energy(m, e, qm)) / (2 * h);
    EXPECT_NEAR(Q(i), fd, tol) << "coordinate " << i << " (body " << i / 6 << ")";
    r.max_error = std::max(r.max_error, std::abs(Q(i) - fd));
  }
  r.max_ratio = r.max_error / tol;
  return r;
}

void print_measured(const std::string& what, const FdReport& r) {
  std::printf("[measured] %s: max |Q + dV/dx| = %.3g N (max |Q| = %.3g N, max V = %.4g J, worst error/tolerance %.3g)\n",
              what.c_str(), r.max_error, r.max_q, r.potential, r.max_ratio);
}

// ---------------------------------------------------------------------------------------------
// 1. Potential forces: Q = −∂V/∂x

// Two free bodies a, b; a bump stop a–b and one ground–a.
const std::string kBumpStops = test::robot(
    "  <link name=\"world\"/>\n" + offset_link("a") + offset_link("b", "-0.04 0.02 0.06", "-0.5 0.1 0.2") + floating("a") +
    floating("b") +
    R"(  <bump_stop name="ab" stiffness="4000" min_length="0.4" max_length="0.6">
    <predecessor link="a"><origin xyz="0.1 0.2 -0.05"/></predecessor>
    <successor link="b"><origin xyz="-0.15 0.05 0.1"/></successor>
  </bump_stop>
  <bump_stop name="ga" stiffness="2500" min_length="0.3" max_length="0.5">
    <predecessor link="world"><origin xyz="0.2 -0.1 0.3"/></predecessor>
    <successor link="a"><origin xyz="-0.1 0.1 0.2"/></successor>
  </bump_stop>
)");

// Poses with the stop lengths set: ga (ground point G to a point) = L_ga, ab = L_ab, random
// rotations and directions.
VecX bump_pose(const Model& m, Perturbation& rng, double L_ab, double L_ga) {
  VecX q(m.nq());
  const BumpStop& ab = m.bump_stops[0];
  const BumpStop& ga = m.bump_stops[1];
  const Mat3 Aa = random_rotation(rng), Ab = random_rotation(rng);
  // ga: P_a = r_a + A_a s_j = G + L_ga u.
  const Vec3 ra = ga.s_i + L_ga * random_unit(rng) - Aa * ga.s_j;
  // ab: P_b = r_b + A_b s_j = P_a + L_ab u.
  const Vec3 Pa = ra + Aa * ab.s_i;
  const Vec3 rb = Pa + L_ab * random_unit(rng) - Ab * ab.s_j;
  set_body_pose(q, 0, {Aa, ra});
  set_body_pose(q, 1, {Ab, rb});
  return q;
}

TEST(ForceElements, BumpStopForceIsMinusTheGradientOfItsPotential) {
  const Model m = test::build(kBumpStops);
  ASSERT_EQ(m.bump_stops.size(), 2u);
  ASSERT_EQ(m.bump_stops[1].body_i, kGround);
  const Effects e = make_effects(m, scene_with({"bumpstops"}));
  ASSERT_TRUE(e.bumpstops);
  Perturbation rng(2024);
  // (ab, ga) lengths: below min / above max of each stop, in every combination, 0.03–0.1 m
  // from the ends (far beyond h = 1e-6: the potential is smooth on each side).
  struct Case {
    const char* name;
    double L_ab, L_ga;
  };
  const Case cases[] = {{"ab below, ga above", 0.33, 0.58}, {"ab above, ga below", 0.67, 0.22},
                        {"ab below, ga below", 0.37, 0.26}, {"ab above, ga above", 0.63, 0.55},
                        {"ab inside, ga below", 0.5, 0.24}};
  FdReport worst;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    for (int rep = 0; rep < 3; ++rep) {
      const VecX q = bump_pose(m, rng, c.L_ab, c.L_ga);
      // Closed form: V = ½ k excess² per stop.
      auto excess = [](double L, double lo, double hi) { return L < lo ? L - lo : (L > hi ? L - hi : 0.0); };
      const double eab = excess(c.L_ab, 0.4, 0.6), ega = excess(c.L_ga, 0.3, 0.5);
      // V from lengths rebuilt through rotations and normalization: relative rounding ~1e-15.
      EXPECT_NEAR(potential_energy(m, e, q), 0.5 * 4000 * eab * eab + 0.5 * 2500 * ega * ega, 1e-12);
      const FdReport r = expect_force_is_minus_gradient(m, e, q);
      worst.merge(r);
      // Closed form of the direction: the force on b's translation is −k·e·u (u from a to b):
      // compressed (e < 0) pushes b away from a, stretched (e > 0) pulls it back.
      const Vec3 Pa = point_state(q, {}, 0, m.bump_stops[0].s_i).p, Pb = point_state(q, {}, 1, m.bump_stops[0].s_j).p;
      const Vec3 u = (Pb - Pa).normalized();
      const VecX Q = element_forces(m, e, q, VecX::Zero(m.ngc()));
      // Q_b is only the ab stop's force; same arithmetic reordered: 1e-12 of |Q| ≤ 400 N.
      EXPECT_LT((Q.segment<3>(6) - (-4000 * eab) * u).norm(), 1e-10);
    }
  }
  print_measured("bump stops (15 poses)", worst);
}

TEST(ForceElements, BumpStopInsideItsRangeHasNoForceAndNoEnergy) {
  const Model m = test::build(kBumpStops);
  const Effects e = make_effects(m, scene_with({"bumpstops"}));
  Perturbation rng(7);
  for (double L : {0.41, 0.5, 0.59}) {
    const VecX q = bump_pose(m, rng, L, 0.4);
    EXPECT_EQ(potential_energy(m, e, q), 0.0);
    EXPECT_EQ(element_forces(m, e, q, VecX::Zero(m.ngc())).cwiseAbs().maxCoeff(), 0.0);
  }
}

// Bump-stop laws from a data sheet: ab a progressive table at its compression end and a cubic at
// its extension end; ga linear (stiffness) at compression and a table at extension. At lengths on
// each side the force is the law's (closed form along the line) and minus the gradient of the
// law's exact integral (the same finite-difference budget as the linear stops; the lengths keep
// every penetration more than h from a table row).
const std::string kBumpStopLaws = test::robot(
    "  <link name=\"world\"/>\n" + offset_link("a") + offset_link("b", "-0.04 0.02 0.06", "-0.5 0.1 0.2") + floating("a") +
    floating("b") +
    R"(  <bump_stop name="ab" min_length="0.4" max_length="0.6">
    <predecessor link="a"><origin xyz="0.1 0.2 -0.05"/></predecessor>
    <successor link="b"><origin xyz="-0.15 0.05 0.1"/></successor>
    <force_deflection end="compression" table="0 0 0.01 50 0.03 600 0.06 4000"/>
    <force_deflection end="extension" polynomial="2000 0 3e5"/>
  </bump_stop>
  <bump_stop name="ga" stiffness="2500" min_length="0.3" max_length="0.5">
    <predecessor link="world"><origin xyz="0.2 -0.1 0.3"/></predecessor>
    <successor link="a"><origin xyz="-0.1 0.1 0.2"/></successor>
    <force_deflection end="extension" table="0 0 0.02 100 0.05 1500"/>
  </bump_stop>
)");

TEST(ForceElements, BumpStopLawsAreTheirCurvesAndMinusTheGradientOfTheirIntegrals) {
  const Model m = test::build(kBumpStopLaws);
  const Effects e = make_effects(m, scene_with({"bumpstops"}));
  Perturbation rng(4711);
  auto table = [](double p, std::vector<double> x, std::vector<double> y) {  // linear between rows, along the last beyond
    size_t k = 0;
    while (k + 2 < x.size() && p > x[k + 1]) ++k;
    return y[k] + (y[k + 1] - y[k]) / (x[k + 1] - x[k]) * (p - x[k]);
  };
  const std::vector<double> ab_x{0, 0.01, 0.03, 0.06}, ab_y{0, 50, 600, 4000}, ga_x{0, 0.02, 0.05}, ga_y{0, 100, 1500};
  // (ab, ga) lengths, and ab's tension there (> 0 pulls together) and the energies.
  struct Case {
    double L_ab, L_ga;
  };
  FdReport worst;
  for (const Case& c : {Case{0.385, 0.46}, Case{0.355, 0.27}, Case{0.62, 0.535}, Case{0.67, 0.56}, Case{0.32, 0.58}}) {
    SCOPED_TRACE(c.L_ab);
    const double pab = c.L_ab < 0.4 ? 0.4 - c.L_ab : c.L_ab - 0.6;
    const double T_ab = c.L_ab < 0.4 ? -table(pab, ab_x, ab_y) : 2000 * pab + 3e5 * pab * pab * pab;
    for (int rep = 0; rep < 3; ++rep) {
      const VecX q = bump_pose(m, rng, c.L_ab, c.L_ga);
      const Vec3 Pa = point_state(q, {}, 0, m.bump_stops[0].s_i).p, Pb = point_state(q, {}, 1, m.bump_stops[0].s_j).p;
      const Vec3 u = (Pb - Pa).normalized();
      const VecX Q = element_forces(m, e, q, VecX::Zero(m.ngc()));
      // Only ab acts on b: −T u on b's translation (rounding: 1e-12 of |Q| ≤ 4 kN).
      EXPECT_LT((Q.segment<3>(6) - (-T_ab) * u).norm(), 1e-9);
      worst.merge(expect_force_is_minus_gradient(m, e, q));
    }
  }
  print_measured("bump-stop laws (15 poses)", worst);
  // The energy is the law's integral: ga at 0.46 is inside its range, ab at compression 0.015:
  // ∫ = ½·0.01·50 + (50 + 50 + 550/0.02·0.005)·0.005/2.
  const VecX q = bump_pose(m, rng, 0.385, 0.46);
  const double f015 = 50 + 550 / 0.02 * 0.005;
  EXPECT_NEAR(potential_energy(m, e, q), 0.5 * 0.01 * 50 + 0.5 * (50 + f015) * 0.005, 1e-12);
}

TEST(ForceElements, BumpStopLawInputErrorsNameTheElement) {
  auto error = [](const std::string& laws, const std::string& attrs = "") {
    try {
      test::build(test::robot("  <link name=\"world\"/>\n" + offset_link("a") + floating("a") + "  <bump_stop name=\"s\"" + attrs +
                              R"( min_length="0.3" max_length="0.5"><predecessor link="world"/><successor link="a"/>)" + laws +
                              "</bump_stop>\n"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error(R"(<force_deflection end="bump" polynomial="1"/>)").find("end must be 'compression', 'extension' or 'both', not 'bump'"),
            std::string::npos);
  EXPECT_NE(error(R"(<force_deflection table="0.01 0 0.02 100"/>)").find("must start at '0 0' (no force at contact)"), std::string::npos);
  EXPECT_NE(error(R"(<force_deflection table="0 0 0.02 -100"/>)").find("its force must be >= 0 (row 2)"), std::string::npos);
  EXPECT_NE(error(R"(<force_deflection polynomial="1"/><force_deflection end="extension" polynomial="2"/>)")
                .find("two <force_deflection> laws for its extension end"),
            std::string::npos);
  EXPECT_NE(error(R"(<force_deflection polynomial="100"/>)", R"( stiffness="100")").find("'stiffness' and a <force_deflection> law at both ends"),
            std::string::npos);
  EXPECT_EQ(error(R"(<force_deflection end="compression" polynomial="100"/>)", R"( stiffness="100")"), "");
}

// Frame link `mount` welded (rotated, offset) to a moving body `carrier` (or to the world),
// left and right points on two other moving bodies.
std::string antiroll_model(bool frame_on_ground) {
  const std::string mount_parent = frame_on_ground ? "world" : "carrier";
  return test::robot("  <link name=\"world\"/>\n" + offset_link("carrier", "0.1 -0.05 0.2", "0.3 0.2 -0.1", 5.0) +
                     "  <link name=\"mount\"/>\n" + offset_link("left_arm", "0.02 0.1 -0.03", "-0.2 0.4 0.1") +
                     offset_link("right_arm", "-0.06 0.03 0.05", "0.5 -0.1 0.3") + floating("carrier") +
                     "  <joint name=\"weld\" type=\"fixed\"><parent link=\"" + mount_parent +
                     "\"/><child link=\"mount\"/><origin xyz=\"0.2 0.1 -0.3\" rpy=\"0.4 -0.3 0.5\"/></joint>\n" +
                     floating("left_arm") + floating("right_arm") +
                     R"(  <antiroll_bar name="arb" stiffness="5000">
    <frame link="mount"/>
    <left link="left_arm"><origin xyz="0.1 0.3 -0.05"/></left>
    <right link="right_arm"><origin xyz="-0.2 0.1 0.04"/></right>
  </antiroll_bar>
)");
}

// h_L − h_R from the link poses (u = z axis of the frame link, O its origin), independent of the
// body-frame bookkeeping in antiroll_bars.cpp.
double antiroll_delta_from_links(const Model& m, const VecX& q) {
  const std::vector<Transform> X = link_poses(m, q);
  const Transform& F = X[m.find_link("mount")];
  const Vec3 u = F.R.col(2);
  const Vec3 PL = X[m.find_link("left_arm")] * Vec3(0.1, 0.3, -0.05);
  const Vec3 PR = X[m.find_link("right_arm")] * Vec3(-0.2, 0.1, 0.04);
  return u.dot(PL - F.p) - u.dot(PR - F.p);
}

TEST(ForceElements, AntiRollBarForceIsMinusTheGradientOfItsPotential) {
  for (bool on_ground : {false, true}) {
    SCOPED_TRACE(on_ground ? "frame on the ground" : "frame on a moving body");
    const Model m = test::build(antiroll_model(on_ground));
    ASSERT_EQ(m.antiroll_bars.size(), 1u);
    ASSERT_EQ(m.antiroll_bars[0].frame == kGround, on_ground);
    const Effects e = make_effects(m, scene_with({"antiroll"}));
    ASSERT_EQ(e.antiroll_offsets.size(), 1u);
    // Δ₀ is h_L − h_R at the file's zero pose (every floating joint at identity).
    const double delta0 = antiroll_delta_from_links(m, forward_kinematics(m));
    EXPECT_NEAR(e.antiroll_offsets[0], delta0, 1e-14);  // O(1) m, two evaluation orders
    Perturbation rng(on_ground ? 31 : 13);
    FdReport worst;
    for (int rep = 0; rep < 5; ++rep) {
      VecX q(m.nq());
      for (int b = 0; b < m.nb(); ++b) set_body_pose(q, b, {random_rotation(rng), Vec3(rng.uniform(), rng.uniform(), rng.uniform())});
      const double d = antiroll_delta_from_links(m, q) - delta0;
      // Closed form ½ k Δ², Δ = O(1) m: V ~ 1e3 J computed two ways, rounding ~1e-13 relative.
      EXPECT_NEAR(potential_energy(m, e, q), 0.5 * 5000 * d * d, 1e-10 * (1 + 2500 * d * d));
      const FdReport r = expect_force_is_minus_gradient(m, e, q);
      worst.merge(r);
      // The pair: −kΔ u on the left point's body, +kΔ u on the right one's (translation parts).
      const Vec3 u = link_poses(m, q)[m.find_link("mount")].R.col(2);
      const VecX Q = element_forces(m, e, q, VecX::Zero(m.ngc()));
      const int L = m.find_body("left_arm"), R = m.find_body("right_arm");
      ASSERT_GE(L, 0);
      ASSERT_GE(R, 0);
      // Same quantities, reordered arithmetic: 1e-12 of |kΔ| ≲ 1e4 N.
      EXPECT_LT((Q.segment<3>(6 * L) + 5000 * d * u).norm(), 1e-8);
      EXPECT_LT((Q.segment<3>(6 * R) - 5000 * d * u).norm(), 1e-8);
      // A torsion bar without mass of its own: with the frame on a moving body the three bodies'
      // forces sum to zero (on the ground the reaction leaves the system).
      if (!on_ground) {
        Vec3 sum = Vec3::Zero();
        for (int b = 0; b < m.nb(); ++b) sum += Q.segment<3>(6 * b);
        EXPECT_LT(sum.norm(), 1e-8);
      }
    }
    print_measured(std::string("anti-roll bar, ") + (on_ground ? "ground frame" : "moving frame") + " (5 poses)", worst);
  }
}

TEST(ForceElements, SpringForceIsMinusTheGradientOfItsPotential) {
  const Model m = test::build(test::robot(
      "  <link name=\"world\"/>\n" + offset_link("a") + offset_link("b", "-0.04 0.02 0.06", "-0.5 0.1 0.2") + floating("a") +
      floating("b") +
      R"(  <spring_damper name="ab" stiffness="3000" damping="200" damping_degressivity="1.3" free_length="0.5">
    <predecessor link="a"><origin xyz="0.1 0.2 -0.05"/></predecessor>
    <successor link="b"><origin xyz="-0.15 0.05 0.1"/></successor>
  </spring_damper>
  <spring_damper name="ga" stiffness="1500" free_length="0.8">
    <predecessor link="world"><origin xyz="0.2 -0.1 0.3"/></predecessor>
    <successor link="a"><origin xyz="-0.1 0.1 0.2"/></successor>
  </spring_damper>
)"));
  const Effects e = make_effects(m, scene_with({"springs"}));
  ASSERT_TRUE(e.springs);
  ASSERT_FALSE(e.dampers);
  Perturbation rng(555);
  FdReport worst;
  for (int rep = 0; rep < 8; ++rep) {
    VecX q(m.nq());
    for (int b = 0; b < m.nb(); ++b) set_body_pose(q, b, {random_rotation(rng), Vec3(rng.uniform(), rng.uniform(), rng.uniform())});
    const FdReport r = expect_force_is_minus_gradient(m, e, q);
    worst.merge(r);
  }
  print_measured("springs (8 poses)", worst);
}

// Spring laws from data sheets (model/curve.hpp): a hardening table with a kink at zero and a
// cubic polynomial, each the gradient of its exact integral at random poses (the same budget as
// above; the poses put no extension within h of a table row).
TEST(ForceElements, SpringLawsAreMinusTheGradientOfTheirPotential) {
  const Model m = test::build(test::robot(
      "  <link name=\"world\"/>\n" + offset_link("a") + offset_link("b", "-0.04 0.02 0.06", "-0.5 0.1 0.2") + floating("a") +
      floating("b") +
      R"(  <spring_damper name="ab" free_length="0.5">
    <predecessor link="a"><origin xyz="0.1 0.2 -0.05"/></predecessor>
    <successor link="b"><origin xyz="-0.15 0.05 0.1"/></successor>
    <force_deflection table="-0.3 -2000 -0.1 -500 0 0 0.05 400 0.2 3000"/>
  </spring_damper>
  <spring_damper name="ga" free_length="0.8">
    <predecessor link="world"><origin xyz="0.2 -0.1 0.3"/></predecessor>
    <successor link="a"><origin xyz="-0.1 0.1 0.2"/></successor>
    <force_deflection polynomial="1500 -300 8000"/>
  </spring_damper>
)"));
  const Effects e = make_effects(m, scene_with({"springs"}));
  Perturbation rng(556);
  FdReport worst;
  for (int rep = 0; rep < 8; ++rep) {
    VecX q(m.nq());
    for (int b = 0; b < m.nb(); ++b) set_body_pose(q, b, {random_rotation(rng), Vec3(rng.uniform(), rng.uniform(), rng.uniform())});
    worst.merge(expect_force_is_minus_gradient(m, e, q));
  }
  print_measured("spring laws: table and cubic (8 poses)", worst);
}

TEST(Curve, PolynomialAndTableValuesSlopesAndIntegrals) {
  Curve p;
  p.kind = Curve::Kind::Polynomial;
  p.c = {1500, -300, 8000};
  for (double x : {-0.4, -0.05, 0.0, 0.1, 0.7}) {
    EXPECT_NEAR(p.value(x), 1500 * x - 300 * x * x + 8000 * x * x * x, 1e-12 * (1 + std::abs(p.value(x))));
    EXPECT_NEAR(p.derivative(x), 1500 - 600 * x + 24000 * x * x, 1e-12 * 24000);
    EXPECT_NEAR(p.integral(x), 750 * x * x - 100 * x * x * x + 2000 * x * x * x * x, 1e-12 * 1000);
  }
  Curve t;
  t.kind = Curve::Kind::Table;
  t.x = {-0.3, -0.1, 0.0, 0.05, 0.2};
  t.y = {-2000, -500, 0, 400, 3000};
  EXPECT_EQ(t.value(0.05), 400.0);
  EXPECT_DOUBLE_EQ(t.value(0.1), 400 + 2600.0 / 0.15 * 0.05);
  EXPECT_DOUBLE_EQ(t.value(0.5), 3000 + 2600.0 / 0.15 * 0.3) << "beyond the last row: along the last segment";
  EXPECT_DOUBLE_EQ(t.value(-0.5), -2000 - 7500.0 * 0.2) << "before the first row: along the first segment";
  EXPECT_DOUBLE_EQ(t.derivative(0.01), 8000.0);
  // The integral against the trapezoid rule on a fine grid (exact on a piecewise-linear F whose
  // rows are grid points: the grid step 1e-3 divides every row).
  for (double x : {-0.45, -0.2, 0.03, 0.2, 0.31}) {
    const int n = static_cast<int>(std::lround(std::abs(x) / 1e-3));
    double v = 0;
    for (int i = 0; i < n; ++i) {
      const double a = std::copysign(i * 1e-3, x), b = std::copysign((i + 1) * 1e-3, x);
      v += 0.5 * (t.value(a) + t.value(b)) * (b - a);
    }
    EXPECT_NEAR(t.integral(x), v, 1e-9) << x;
  }
  EXPECT_EQ(t.integral(0.0), 0.0);
}

TEST(ForceElements, SpringLawInputErrorsNameTheElement) {
  auto error = [](const std::string& law, const std::string& attrs = "") {
    try {
      test::build(test::robot("  <link name=\"world\"/>\n" + offset_link("a") + floating("a") + "  <spring_damper name=\"s\"" + attrs +
                              R"( free_length="0.5"><predecessor link="world"/><successor link="a"/>)" + law + "</spring_damper>\n"));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("<force_deflection/>").find("needs exactly one of 'polynomial'"), std::string::npos);
  EXPECT_NE(error(R"(<force_deflection table="0 0 1"/>)").find("needs pairs 'extension force', at least two, not 3 numbers"), std::string::npos);
  EXPECT_NE(error(R"(<force_deflection table="0 0 0 1"/>)").find("the extension values must increase (row 2)"), std::string::npos);
  EXPECT_NE(error(R"(<force_velocity polynomial="1 x"/>)").find("must be finite numbers, not '1 x'"), std::string::npos);
  EXPECT_NE(error(R"(<force_deflection polynomial="100"/>)", R"( stiffness="100")").find("both 'stiffness' and <force_deflection>"),
            std::string::npos);
  EXPECT_NE(error(R"(<force_velocity table="-1 -10 1 10"/>)", R"( damping="3")").find("both 'damping' and <force_velocity>"), std::string::npos);
  EXPECT_EQ(error(R"(<force_velocity table="-1 -10 1 10"/>)"), "");
}

// ---------------------------------------------------------------------------------------------
// 2. Degressive damper: tension c·ℓ̇/(1 + d|ℓ̇|)

std::string damper_slider(double degressivity) {
  return test::robot(R"(  <link name="ground"/>
  <link name="slider"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="ground"/><child link="slider"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <spring_damper name="d" stiffness="0" damping="4000" damping_degressivity=")" +
                     std::to_string(degressivity) + R"(" free_length="1">
    <predecessor link="ground"><origin xyz="-1 0 0"/></predecessor>
    <successor link="slider"/>
  </spring_damper>
)");
}

TEST(ForceElements, DegressiveDamperFollowsItsRateLaw) {
  for (double d : {1.3, 0.0}) {
    SCOPED_TRACE("degressivity " + std::to_string(d));
    const Model m = test::build(damper_slider(d));
    ASSERT_EQ(m.spring_dampers[0].degressivity, d);
    const Effects e = make_effects(m, scene_with({"dampers"}));
    VecX q = forward_kinematics(m, {{"slide", 0.2}});  // ℓ = 1.2 m along +x
    for (double rate : {-2.0, -0.3, 0.0, 0.05, 0.5, 3.0}) {
      VecX v = VecX::Zero(m.ngc());
      v(0) = rate;  // ℓ̇ = ẋ: the line is the x axis
      const VecX Q = element_forces(m, e, q, v);
      const double tension = 4000 * rate / (1 + d * std::abs(rate));
      // One division and a product: 1e-12 relative of |T| ≤ 1.2e4 N.
      EXPECT_NEAR(Q(0), -tension, 1e-12 * (1 + std::abs(tension))) << "rate " << rate;
      EXPECT_NEAR(Q.segment<2>(1).norm(), 0.0, 1e-12);  // u = ±x exactly: only rounding in y, z
      if (d == 0.0) {
        EXPECT_NEAR(Q(0), -4000 * rate, 1e-9) << "d = 0 is the linear law";  // ≤ 1.2e4 N, rounding ~1e-12
      }
    }
  }
}

// A degressive damper from its data sheet (force_velocity table, asymmetric between
// bump and rebound): the tension at each rate is the table's, linear between rows.
TEST(ForceElements, DamperTableFollowsItsRows) {
  std::string xml = damper_slider(0.0);
  xml.replace(xml.find(R"( stiffness="0" damping="4000" damping_degressivity="0.000000")"),
              std::string(R"( stiffness="0" damping="4000" damping_degressivity="0.000000")").size(), "");
  xml.replace(xml.find("</spring_damper>"), 0, R"(<force_velocity table="-1 -1800 -0.1 -900 0 0 0.1 400 1 1200"/>)");
  const Model m = test::build(xml);
  ASSERT_FALSE(m.spring_dampers[0].damper_law.empty());
  const Effects e = make_effects(m, scene_with({"dampers"}));
  const VecX q = forward_kinematics(m, {{"slide", 0.2}});
  for (const auto& [rate, tension] : std::vector<std::pair<double, double>>{
           {-2.0, -1800 - 1000.0 * 1.0}, {-0.1, -900}, {-0.05, -450}, {0.0, 0.0}, {0.1, 400}, {0.55, 800}, {1.0, 1200}}) {
    VecX v = VecX::Zero(m.ngc());
    v(0) = rate;
    EXPECT_NEAR(element_forces(m, e, q, v)(0), -tension, 1e-9) << "rate " << rate;  // interpolation: rounding of ≤ 3e3 N
  }
}

TEST(ForceElements, DegressiveDamperBetweenTwoMovingBodies) {
  // Random poses and velocities of two free bodies: ℓ̇ by central differences of ℓ along the motion
  // q ⊞ t·v, ∇ℓ by central differences along each increment, and Q = −T(ℓ̇)·∇ℓ.
  const Model m = test::build(test::robot(
      "  <link name=\"world\"/>\n" + offset_link("a") + offset_link("b", "-0.04 0.02 0.06", "-0.5 0.1 0.2") + floating("a") +
      floating("b") +
      R"(  <spring_damper name="ab" stiffness="0" damping="2500" damping_degressivity="0.8" free_length="0.5">
    <predecessor link="a"><origin xyz="0.1 0.2 -0.05"/></predecessor>
    <successor link="b"><origin xyz="-0.15 0.05 0.1"/></successor>
  </spring_damper>
)"));
  const Effects e = make_effects(m, scene_with({"dampers"}));
  const SpringDamper& sd = m.spring_dampers[0];
  auto length = [&](const VecX& q) { return (point_state(q, {}, 1, sd.s_j).p - point_state(q, {}, 0, sd.s_i).p).norm(); };
  Perturbation rng(77);
  double worst = 0.0;
  for (int rep = 0; rep < 6; ++rep) {
    VecX q(m.nq());
    for (int b = 0; b < m.nb(); ++b) set_body_pose(q, b, {random_rotation(rng), Vec3(rng.uniform(), rng.uniform(), rng.uniform())});
    VecX v(m.ngc());
    for (int i = 0; i < v.size(); ++i) v(i) = 2.0 * rng.uniform();
    // h = 1e-6 on ℓ = O(1) m: truncation h²·|ℓ'''| ~ 1e-12, rounding ε/h ~ 2e-10 m/s.
    const double h = 1e-6;
    VecX qp = q, qm = q;
    apply_increment(qp, h * v);
    apply_increment(qm, -h * v);
    const double rate = (length(qp) - length(qm)) / (2 * h);
    const double T = 2500 * rate / (1 + 0.8 * std::abs(rate));
    const VecX Q = element_forces(m, e, q, v);
    for (int i = 0; i < m.ngc(); ++i) {
      VecX dq = VecX::Zero(m.ngc());
      dq(i) = h;
      VecX a = q, b = q;
      apply_increment(a, dq);
      apply_increment(b, -dq);
      const double grad = (length(a) - length(b)) / (2 * h);
      // |T| ≤ 3125 N times the ≈ 2e-10 errors of ℓ̇ and ∇ℓ: ≲ 1e-6 N; 1e-5 leaves 10×.
      EXPECT_NEAR(Q(i), -T * grad, 1e-5) << "coordinate " << i;
      worst = std::max(worst, std::abs(Q(i) + T * grad));
    }
  }
  std::printf("[measured] degressive damper, two moving bodies: max |Q + T(l') grad l| = %.3g N\n", worst);
}

// ---------------------------------------------------------------------------------------------
// 3. Driver rows: Φ = q_joint − f, Φ_q, ν = ḟ, γ = −q̈_e + f̈

// Φ_q by central differences (h = 1e-6): truncation h²/6·|Φ'''| ~ 1e-13, rounding ε/h ~ 2e-10 for
// O(1) geometry; 1e-8 is safe and catches any wrong term (O(1)).
double expect_jacobian_matches_fd(const Model& m, const VecX& q, ConstraintWorkspace& ws) {
  RowSparse J = make_constraint_jacobian(m);
  VecX phi, plus, minus;
  evaluate_constraints(m, q, ws, phi, &J);
  const MatX Jd(J);
  const double h = 1e-6;
  double worst = 0.0;
  for (int c = 0; c < m.ngc(); ++c) {
    VecX dq = VecX::Zero(m.ngc());
    dq(c) = h;
    VecX qp = q, qm = q;
    apply_increment(qp, dq);
    apply_increment(qm, -dq);
    evaluate_constraints(m, qp, ws, plus, nullptr);
    evaluate_constraints(m, qm, ws, minus, nullptr);
    const VecX fd = (plus - minus) / (2 * h);
    for (int r = 0; r < m.ncn(); ++r) {
      EXPECT_NEAR(Jd(r, c), fd(r), 1e-8) << m.row_labels[r] << ", column " << c;
      worst = std::max(worst, std::abs(Jd(r, c) - fd(r)));
    }
  }
  return worst;
}

// γ along the motion q(t) = q ⊞ t·v (constant ṙ, ω'): −d/dt(Φ_q v) by central differences with
// ε = 1e-6, plus f̈ on the driver rows (Φ_tt = −f̈); same budget as the Jacobian, and v = O(2)
// doubles the second derivative: 1e-7.
double expect_gamma_matches_fd(const Model& m, const VecX& q, const VecX& v, ConstraintWorkspace& ws) {
  RowSparse J = make_constraint_jacobian(m);
  VecX phi, gamma;
  evaluate_gamma(m, q, v, ws, gamma);
  const double eps = 1e-6;
  VecX qp = q, qm = q;
  apply_increment(qp, eps * v);
  apply_increment(qm, -eps * v);
  evaluate_constraints(m, qp, ws, phi, &J);
  const VecX plus = J * v;
  evaluate_constraints(m, qm, ws, phi, &J);
  const VecX minus = J * v;
  VecX expected = -(plus - minus) / (2 * eps);
  for (size_t d = 0; d < m.drivers.size(); ++d) expected(m.drivers[d].row) += ws.drivers[d].accel;
  double worst = 0.0;
  for (int r = 0; r < m.ncn(); ++r) {
    EXPECT_NEAR(gamma(r), expected(r), 1e-7) << m.row_labels[r];
    worst = std::max(worst, std::abs(gamma(r) - expected(r)));
  }
  return worst;
}

struct DriverCase {
  const char* name;
  std::string xml;
  const char* driven;
  double driven_value;
};

std::vector<DriverCase> driver_cases() {
  const std::string links = "  <link name=\"world\"/>\n" + offset_link("a") + offset_link("b", "-0.04 0.02 0.06", "-0.5 0.1 0.2");
  return {
      {"prismatic",
       test::robot(links + R"(  <joint name="turn" type="continuous"><parent link="world"/><child link="a"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.2 0.1 0"/><axis xyz="0 0.3 1"/></joint>
  <joint name="rack" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 -0.1 0.2" rpy="0.1 0.4 -0.2"/><axis xyz="0.2 1 0.1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <driver name="steer" joint="rack"/>
)"),
       "rack", 0.12},
      {"revolute",
       test::robot(links + R"(  <joint name="lift" type="prismatic"><parent link="world"/><child link="a"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.2 0.1 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="spin" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 -0.1 0.2" rpy="0.1 0.4 -0.2"/><axis xyz="0.3 0.2 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <driver name="steer" joint="spin"/>
)"),
       "spin", 0.7},
  };
}

TEST(ForceElements, DriverRowIsJointCoordinateMinusPrescribedMotion) {
  for (const DriverCase& c : driver_cases()) {
    SCOPED_TRACE(c.name);
    const Model m = test::build(c.xml);
    ASSERT_EQ(m.drivers.size(), 1u);
    const int row = m.drivers[0].row, joint = m.drivers[0].joint;
    EXPECT_EQ(row, m.ncn() - 1) << "driver rows come last";
    EXPECT_EQ(m.joints[joint].name, c.driven);
    ConstraintWorkspace ws(m);
    ws.drivers[0] = {0.1, 0.4, 0.7};  // f, ḟ, f̈
    // On the tree pose: every joint row holds, the driver row is q − f.
    const VecX q0 = forward_kinematics(m, {{c.driven, c.driven_value}});
    VecX phi;
    evaluate_constraints(m, q0, ws, phi, nullptr);
    // O(1) poses from a few compositions: rounding ~1e-15.
    EXPECT_NEAR(phi(row), c.driven_value - 0.1, 1e-14);
    for (int r = 0; r < m.ncn(); ++r)
      if (r != row) {
        EXPECT_NEAR(phi(r), 0.0, 1e-14) << m.row_labels[r];
      }
    // Off the manifold: still joint_coordinate − f.
    VecX q = q0;
    Perturbation rng(41);
    rng.apply(q, m.nb(), 0.2, 0.2);
    evaluate_constraints(m, q, ws, phi, nullptr);
    EXPECT_NEAR(phi(row), joint_coordinate(m, joint, q, kNaN) - 0.1, 1e-15);  // the same computation, one subtraction
    const double ej = expect_jacobian_matches_fd(m, q, ws);
    // ν = −Φ_t: ḟ on the driver row, zero elsewhere.
    VecX nu;
    evaluate_velocity_rhs(m, ws, nu);
    ASSERT_EQ(nu.size(), m.ncn());
    for (int r = 0; r < m.ncn(); ++r) EXPECT_EQ(nu(r), r == row ? 0.4 : 0.0) << m.row_labels[r];
    VecX v(m.ngc());
    for (int i = 0; i < v.size(); ++i) v(i) = 2.0 * rng.uniform();
    const double eg = expect_gamma_matches_fd(m, q, v, ws);
    // γ of the driver row alone: −q̈_e + f̈ (q̈_e from joint_coordinate_rates).
    VecX gamma;
    evaluate_gamma(m, q, v, ws, gamma);
    EXPECT_NEAR(gamma(row), -joint_coordinate_rates(m, joint, q, v, kNaN).accel_extra + 0.7, 1e-14);  // same terms, O(10) values
    std::printf("[measured] driver on a %s joint: max |Phi_q - FD| = %.3g, max |gamma - FD| = %.3g\n", c.name, ej, eg);
  }
}

TEST(ForceElements, DriverRowRateMatchesTheJointRate) {
  // Along q ⊞ t·v the driver row changes at Φ_q v = q̇_joint (ḟ is in ν, not in Φ_q).
  for (const DriverCase& c : driver_cases()) {
    SCOPED_TRACE(c.name);
    const Model m = test::build(c.xml);
    ConstraintWorkspace ws(m);
    VecX q = forward_kinematics(m, {{c.driven, c.driven_value}});
    Perturbation rng(9);
    VecX v(m.ngc());
    for (int i = 0; i < v.size(); ++i) v(i) = rng.uniform();
    RowSparse J = make_constraint_jacobian(m);
    VecX phi;
    evaluate_constraints(m, q, ws, phi, &J);
    const double rate = (J * v)(m.drivers[0].row);
    // Two evaluations of the same gradient: rounding only.
    EXPECT_NEAR(rate, joint_coordinate_rates(m, m.drivers[0].joint, q, v, kNaN).rate, 1e-13);
  }
}

// ---------------------------------------------------------------------------------------------
// 4. Tyres

// One wheel on a floating joint: a disc of radius 0.3 about the link's y axis through the link
// origin; `inertial_xyz` offsets the body frame (COM) from it, `tire_xyz` the wheel centre.
std::string wheel_model(const std::string& inertial_xyz = "0 0 0", const std::string& tire_xyz = "0 0 0") {
  return test::robot(R"(  <link name="world"/>
  <link name="wheel"><inertial><origin xyz=")" + inertial_xyz + R"("/><mass value="20"/>
    <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.5"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="wheel"/></joint>
  <tire name="w" link="wheel" radius="0.3" width="0.2">
    <origin xyz=")" + tire_xyz + R"("/>
    <axis xyz="0 1 0"/>
    <vertical stiffness="200000" damping="1000"/>
    <rolling_resistance coefficient="0.015"/>
    <cornering nominal_load="3000" c1="80000" c2="150000"/>
    <fiala umax="1.0" umin="0.8" cslip="100000"/>
  </tire>
)");
}

TireSet tire_set(const Model& m, const std::string& law, double road = 0.0) {
  TireSettings s;
  s.model = law;
  s.road_height = road;
  return make_tire_set(m, s);
}

// The wheel's link frame at the world pose (yaw ψ about z, then camber γ about the heading x),
// centre at C; the body frame is the link frame when the inertial has no offset.
VecX wheel_pose(const Model& m, const Vec3& C, double camber, double yaw = 0.0) {
  VecX q(m.nq());
  const Mat3 R = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(camber, Vec3::UnitX())).toRotationMatrix();
  const Transform X_WL{R, C};
  set_body_pose(q, 0, X_WL * m.links[m.find_link("wheel")].X_BL.inverse());
  return q;
}

TEST(Tires, DeflectionAndContactPointFollowTheDiscGeometry) {
  const Model m = test::build(wheel_model());
  const double R = 0.3, road = 0.05;
  const TireSet set = tire_set(m, "linear", road);
  const VecX v0 = VecX::Zero(m.ngc());
  struct Case {
    double h, camber, yaw;
  };
  for (const Case& c : {Case{0.28, 0.0, 0.0}, Case{0.29, 0.1, 0.0}, Case{0.27, -0.15, 0.6}, Case{0.25, 0.2, -2.0}}) {
    SCOPED_TRACE("h " + std::to_string(c.h) + " camber " + std::to_string(c.camber) + " yaw " + std::to_string(c.yaw));
    const Vec3 C(1.0, 2.0, road + c.h);
    const VecX q = wheel_pose(m, C, c.camber, c.yaw);
    const TireContact t = tire_contact(m, set, 0, q, v0, 0.0);
    ASSERT_TRUE(t.in_contact);
    // δ = R|d_z| − h with |d_z| = cos γ for a disc cambered by γ (the lowest rim point is R cos γ
    // below the centre); a few trigonometric evaluations: 1e-15.
    EXPECT_NEAR(t.deflection, R * std::cos(c.camber) - c.h, 1e-15);
    // P = C + d·h/|d_z|, d = R_z(ψ)(0, sin γ, −cos γ): on the road, h·tan γ to the side.
    const Mat3 Rz = Eigen::AngleAxisd(c.yaw, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 P = C + Rz * Vec3(0, std::tan(c.camber) * c.h, -c.h);
    // O(1) m coordinates through one quaternion rotation: a few ε, so 1e-15 (≈ 5 ε·|C|).
    EXPECT_LT((t.point - P).norm(), 1e-15);
    EXPECT_NEAR(t.point.z(), road, 1e-15);
    // ISO wheel axes: heading along the yawed x, lateral to the left, n up.
    EXPECT_LT((t.e_x - Rz.col(0)).norm(), 1e-15);
    EXPECT_LT((t.e_y - Rz.col(1)).norm(), 1e-15);
    EXPECT_EQ(t.n, Vec3::UnitZ());
    // At rest: F_z = k δ, no slip force, no rolling resistance (tanh(0) = 0).
    EXPECT_NEAR(t.fz, 200000 * t.deflection, 1e-9);  // ≈ 4e3 N, rounding ~1e-12
    EXPECT_EQ(t.alpha, 0.0);
    EXPECT_EQ(t.force.fy, 0.0);
    EXPECT_EQ(t.force.fx, 0.0);
  }
}

TEST(Tires, NoForceWithoutPenetration) {
  const Model m = test::build(wheel_model());
  const TireSet set = tire_set(m, "linear");
  Effects e;
  e.tires = set;
  const VecX v0 = VecX::Zero(m.ngc());
  // h > R upright; and R cos γ < h < R cambered (the rim's lowest point is above the road).
  struct Case {
    double h, camber;
  };
  for (const Case& c : {Case{0.31, 0.0}, Case{0.3 + 1e-9, 0.0}, Case{0.29, 0.3}}) {
    const VecX q = wheel_pose(m, Vec3(0, 0, c.h), c.camber);
    EXPECT_FALSE(tire_contact(m, set, 0, q, v0, 0.0).in_contact) << c.h << " " << c.camber;
    EXPECT_EQ(element_forces(m, e, q, v0).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(potential_energy(m, e, q), 0.0);
  }
}

TEST(Tires, VerticalForceAtRestIsMinusTheTranslationalGradientOfTheTyreSpring) {
  // At rest the tyre force is k δ n at the contact point P; along the translations of the wheel it
  // is −∂(½ k δ²)/∂r. (Along rotations it is not: the force acts at P on the road, whose lever arm
  // about the centre is h/|d_z| = R − δ/|d_z|, not the disc's R. A modelling choice, measured and
  // printed here rather than asserted; the energy is never tracked with tyres.)
  const Model m = test::build(wheel_model());
  Effects e;
  e.tires = tire_set(m, "linear");
  const VecX q = wheel_pose(m, Vec3(0.2, -0.1, 0.28), 0.1, 0.5);
  const VecX Q = element_forces(m, e, q, VecX::Zero(m.ngc()));
  const double h = 1e-6;
  double rot_mismatch = 0.0, rot_size = 0.0;
  for (int i = 0; i < 6; ++i) {
    VecX dq = VecX::Zero(m.ngc());
    dq(i) = h;
    VecX qp = q, qm = q;
    apply_increment(qp, dq);
    apply_increment(qm, -dq);
    const double fd = -(potential_energy(m, e, qp) - potential_energy(m, e, qm)) / (2 * h);
    if (i < 3) {
      // V ≈ ½·2e5·0.018² ≈ 32 J, |Q| ≈ 3.6e3 N: rounding (ε/h)(|V| + 2|Q|·0.3 m) ≈ 3e-7 N,
      // truncation h²·k ≈ 2e-7 N (V is quadratic in r_z): 1e-5 N leaves 30×.
      EXPECT_NEAR(Q(i), fd, 1e-5) << "coordinate " << i;
    } else {
      rot_mismatch = std::max(rot_mismatch, std::abs(Q(i) - fd));
      rot_size = std::max(rot_size, std::abs(fd));
    }
  }
  std::printf("[measured] tyre at rest: rotational Q vs -dV/dtheta differ by %.3g N m of %.3g N m (%.2g%%; delta/R = %.2g%%)\n",
              rot_mismatch, rot_size, 100 * rot_mismatch / rot_size,
              100 * tire_contact(m, *e.tires, 0, q, VecX::Zero(m.ngc()), 0.0).deflection / 0.3);
}

TEST(Tires, VerticalForceIsSpringPlusDamperAndNeverPulls) {
  const Model m = test::build(wheel_model());
  const TireSet set = tire_set(m, "linear");
  const VecX q = wheel_pose(m, Vec3(0, 0, 0.28), 0.0);  // δ = 0.02 m
  VecX v = VecX::Zero(m.ngc());
  v(2) = -0.2;  // moving down: δ̇ = −ż = 0.2 m/s
  TireContact t = tire_contact(m, set, 0, q, v, 0.0);
  // k δ + c δ̇ = 4000 + 200 N; products of exact-ish decimals: 1e-9 N.
  EXPECT_NEAR(t.fz, 200000 * 0.02 + 1000 * 0.2, 1e-9);
  v(2) = 0.5;  // rebounding: 4000 − 500
  EXPECT_NEAR(tire_contact(m, set, 0, q, v, 0.0).fz, 4000 - 500, 1e-9);
  v(2) = 5.0;  // rebounding fast: k δ + c δ̇ < 0 → no tension
  t = tire_contact(m, set, 0, q, v, 0.0);
  EXPECT_EQ(t.fz, 0.0);
  // δ̇ is the wheel centre's: spinning about the axle (ω' along y) does not change F_z.
  v.setZero();
  v(2) = -0.2;
  v(4) = 30.0;
  EXPECT_NEAR(tire_contact(m, set, 0, q, v, 0.0).fz, 4200, 1e-9);
}

TEST(Tires, SlipAngleSignFollowsIso) {
  const Model m = test::build(wheel_model());
  const TireSet set = tire_set(m, "linear");
  const VecX q = wheel_pose(m, Vec3(0, 0, 0.28), 0.0);
  struct Case {
    double vx, vy, alpha;
  };
  // α = atan(V_y / max(|V_x|, 0.1)): forward or backward the sign follows V_y.
  for (const Case& c : {Case{10.0, 0.1, std::atan(0.01)}, Case{10.0, -0.1, -std::atan(0.01)}, Case{-10.0, 0.1, std::atan(0.01)},
                        Case{0.0, 0.05, std::atan(0.5)}}) {
    SCOPED_TRACE("V = (" + std::to_string(c.vx) + ", " + std::to_string(c.vy) + ")");
    VecX v = VecX::Zero(m.ngc());
    v(0) = c.vx;
    v(1) = c.vy;
    const TireContact t = tire_contact(m, set, 0, q, v, 0.0);
    ASSERT_TRUE(t.in_contact);
    EXPECT_NEAR(t.alpha, c.alpha, 1e-15);  // atan of the same ratio up to e_y's rounding
    EXPECT_NEAR(t.vx, c.vx, 1e-14);  // e_x from a normalized cross product: rounding only
    // ISO: F_y = −C_α α (linear law), so F_y < 0 for α > 0.
    const double Ca = tmeasy_cornering_stiffness(set.units[0].params, t.fz);
    EXPECT_GT(Ca, 0.0);
    EXPECT_NEAR(t.force.fy, -Ca * c.alpha, 1e-9 * Ca);  // |α| ≤ 0.5: rounding ~1e-16·C_α
    EXPECT_LT(t.force.fy * c.alpha, 0.0);
  }
}

TEST(Tires, RollingResistanceOpposesTheForwardSpeed) {
  const Model m = test::build(wheel_model());
  const TireSet set = tire_set(m, "linear");
  const VecX q = wheel_pose(m, Vec3(0, 0, 0.28), 0.0, 0.4);  // heading yawed by 0.4 rad
  const Vec3 heading(std::cos(0.4), std::sin(0.4), 0);
  for (double speed : {10.0, -10.0, 0.05}) {
    VecX v = VecX::Zero(m.ngc());
    v.head<3>() = speed * heading;
    const TireContact t = tire_contact(m, set, 0, q, v, 0.0);
    // Heading and velocity from the same angle: rounding of O(10) m/s values, ~1e-15.
    EXPECT_NEAR(t.vx, speed, 1e-14);
    EXPECT_NEAR(t.alpha, 0.0, 1e-15);
    // −f_r F_z tanh(V_x / 0.1): ≈ −f_r F_z at 10 m/s (tanh(100) = 1), blended near rest.
    EXPECT_NEAR(t.force.fx, -0.015 * t.fz * std::tanh(speed / 0.1), 1e-12 * t.fz);  // same formula: rounding
    EXPECT_LT(t.force.fx * speed, 0.0);
    // The drive force adds to it.
    EXPECT_NEAR(tire_contact(m, set, 0, q, v, 150.0).force.fx, t.force.fx + 150.0, 1e-9);  // one addition of O(100) N
  }
}

TEST(Tires, GeneralizedForceIsTheContactForceAndAligningMoment) {
  // Fiala (it has M_z), cambered and yawed wheel, COM off the wheel centre, spinning and sliding:
  // Q = [F; Aᵀ((P − r) × F) + Aᵀ(M_z n)] with F = F_x e_x + F_y e_y + F_z n at the contact P.
  const Model m = test::build(wheel_model("0.01 0.04 -0.02", "0.02 -0.05 0.01"));
  const TireSet set = tire_set(m, "fiala");
  Effects e;
  e.tires = set;
  const VecX q = wheel_pose(m, Vec3(0.3, -0.2, 0.27), 0.05, 0.3);
  VecX v = VecX::Zero(m.ngc());
  // 12 m/s along the heading (yaw 0.3), 0.3 m/s to its left, compressing at 0.1 m/s.
  v.head<3>() = 12.0 * Vec3(std::cos(0.3), std::sin(0.3), 0) + 0.3 * Vec3(-std::sin(0.3), std::cos(0.3), 0) - 0.1 * Vec3::UnitZ();
  v.tail<3>() << 0.4, -0.5, 0.8;   // ω' (body axes): a knuckle's (the wheel has no spin coordinate)
  const TireContact t = tire_contact(m, set, 0, q, v, 0.0);
  ASSERT_TRUE(t.in_contact);
  EXPECT_NE(t.force.mz, 0.0);
  EXPECT_NE(t.force.fy, 0.0);
  // Slips from the knuckle's material point at P: V = ṙ + ω × (P − r).
  const Transform X = body_pose(q, 0);
  const Vec3 w = X.R * v.tail<3>();
  const Vec3 VP = v.head<3>() + w.cross(t.point - X.p);
  // Same vectors, another order of operations: rounding of O(10) m/s, and of α = O(0.03).
  EXPECT_NEAR(t.vx, VP.dot(t.e_x), 1e-13);
  EXPECT_NEAR(t.alpha, std::atan(VP.dot(t.e_y) / std::max(std::abs(VP.dot(t.e_x)), 0.1)), 1e-15);
  // F_z = k δ − c Ċ·n with Ċ the wheel centre's velocity.
  const Vec3 C = X * m.tires[0].center;
  const Vec3 Cdot = v.head<3>() + w.cross(C - X.p);
  EXPECT_NEAR(t.fz, std::max(0.0, 200000 * t.deflection - 1000 * Cdot.z()), 1e-9);  // ≈ 4e3 N: rounding ~1e-12
  const Vec3 F = t.force.fx * t.e_x + t.force.fy * t.e_y + t.fz * t.n;
  const VecX Q = element_forces(m, e, q, v);
  // Same products in another order (|F| ~ 5e3 N, |P − r| ~ 0.3 m): 1e-12 relative.
  EXPECT_LT((Q.head<3>() - F).norm(), 1e-12 * F.norm());
  const Vec3 torque = X.R.transpose() * ((t.point - X.p).cross(F) + t.force.mz * t.n);
  EXPECT_LT((Q.tail<3>() - torque).norm(), 1e-12 * F.norm()) << "Q_θ' = " << Q.tail<3>().transpose() << ", expected "
                                                            << torque.transpose();
}

// A carrier on a floating joint and a wheel on a continuous spin joint about the carrier's y
// (the spinning-wheel layout of vehicle_spin.urdf), with the UA and longitudinal groups.
std::string spinning_wheel_model(double relaxation = 0.5) {
  return test::robot(R"(  <link name="world"/>
  <link name="carrier"><inertial><mass value="10"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="wheel"><inertial><mass value="20"/>
    <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.5"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="carrier"/></joint>
  <joint name="spin" type="continuous"><parent link="carrier"/><child link="wheel"/><axis xyz="0 1 0"/></joint>
  <tire name="w" link="wheel" radius="0.3" width="0.2">
    <axis xyz="0 1 0"/>
    <vertical stiffness="200000" damping="1000"/>
    <rolling_resistance coefficient="0.015"/>
    <cornering nominal_load="3000" c1="80000" c2="150000"/>
    <fiala umax="1.0" umin="0.8" cslip="100000"/>
    <ua calpha="90000" cslip="100000" umax="1.0" umin="0.8" relaxation_length=")" + std::to_string(relaxation) + R"("/>
    <longitudinal stiffness="100000" mu="1.2"/>
  </tire>
)");
}

// Carrier and wheel at the pose with the wheel centre at C (identity orientation), both moving at
// V along x and pitching at p about y, the wheel spinning at Ω about y relative to the carrier.
struct SpinState {
  VecX q, v;
};
SpinState spin_state(const Model& m, const Vec3& C, const Vec3& V, double omega, double pitch = 0.0) {
  SpinState s{forward_kinematics(m, {}), VecX::Zero(m.ngc())};
  for (int b = 0; b < m.nb(); ++b) {
    set_body_pose(s.q, b, Transform{Mat3::Identity(), C});
    s.v.segment<3>(6 * b) = V;
    s.v(6 * b + 4) = pitch;
  }
  s.v(6 * m.links[m.find_link("wheel")].body + 4) += omega;
  return s;
}

TEST(Tires, SpinningWheelSlipRatioIsTheRollingSpeedAgainstTheCarriersSpeed) {
  const Model m = test::build(spinning_wheel_model());
  const TireSet set = tire_set(m, "fiala");
  ASSERT_TRUE(set.units[0].spins());
  const int wheel = m.links[m.find_link("wheel")].body, carrier = m.links[m.find_link("carrier")].body;
  EXPECT_EQ(set.units[0].carrier, carrier);
  const double r = 0.28;  // h = 0.28 above the road: δ = 0.02 and the loaded radius |P − C| = 0.28
  for (double omega : {10.0 / r, 0.0, 12.0 / r, 9.0 / r}) {
    SCOPED_TRACE("Ω = " + std::to_string(omega));
    const SpinState s = spin_state(m, Vec3(0, 0, r), Vec3(10, 0.1, 0), omega);
    const TireContact t = tire_contact(m, set, 0, s.q, s.v, 0.0);
    ASSERT_TRUE(t.in_contact);
    // κ = (ΩR − V_x)/|V_x| with R = 0.28, V_x = 10: rounding of O(10) m/s values, 1e-14.
    EXPECT_NEAR(t.kappa, (omega * r - 10.0) / 10.0, 1e-14);
    EXPECT_NEAR(t.vx, 10.0, 1e-14);
    // The spin moves P along e_x only: α is the carrier's, atan(0.1/10).
    EXPECT_NEAR(t.alpha, std::atan(0.01), 1e-15);
    EXPECT_NEAR(relative_spin_rate(set, 0, s.q, s.v), omega, 1e-13);
    // F_x is the law's at κ; the rolling resistance is a moment, not in F_x.
    EXPECT_EQ(t.force.fx, tire_force(TireModel::Fiala, set.units[0].params, t.fz, t.alpha, t.kappa).fx);
    EXPECT_NEAR(t.rolling_moment, -0.015 * t.fz * r, 1e-12 * t.fz);
  }
  (void)wheel;
  // The carrier's own rotation about the axis (a chassis pitching at p) is not spin: V_x is the
  // carrier's point at P, V − p r (y × (−r z) = −r x), and Ω the rate relative to the carrier.
  // Regression: the wheel's whole rotation about a was once taken for its spin.
  const double p = 2.0, omega = 11.0 / r;
  const SpinState s = spin_state(m, Vec3(0, 0, r), Vec3(10, 0, 0), omega, p);
  const TireContact t = tire_contact(m, set, 0, s.q, s.v, 0.0);
  EXPECT_NEAR(t.vx, 10.0 - p * r, 1e-14);
  EXPECT_NEAR(t.kappa, (omega * r - (10.0 - p * r)) / (10.0 - p * r), 1e-14);
  EXPECT_NEAR(relative_spin_rate(set, 0, s.q, s.v), omega, 1e-13);
  // The welded wheel keeps κ = 0 however its knuckle turns (vehicle-data §8: free rolling).
  const Model welded = test::build(wheel_model());
  const TireSet wset = tire_set(welded, "fiala");
  EXPECT_FALSE(wset.units[0].spins());
  VecX q = wheel_pose(welded, Vec3(0, 0, 0.28), 0.0), v = VecX::Zero(welded.ngc());
  v(0) = 10.0;
  v(4) = 20.0;
  EXPECT_EQ(tire_contact(welded, wset, 0, q, v, 0.0).kappa, 0.0);
}

TEST(Tires, DriveAndBrakeAreTorquesBetweenWheelAndCarrier) {
  const Model m = test::build(spinning_wheel_model());
  TireSettings settings;
  settings.model = "fiala";
  settings.brake_torque = {{0.0, 0.0}, {1.0, 400.0}};
  const TireSet set = make_tire_set(m, settings);
  EXPECT_DOUBLE_EQ(set.units[0].brake_share, 1.0);  // the only braked wheel takes it all
  const int wheel = m.links[m.find_link("wheel")].body, carrier = m.links[m.find_link("carrier")].body;
  const SpinState s = spin_state(m, Vec3(0, 0, 0.28), Vec3(10, 0, 0), 1.0);
  const std::vector<char> driven = {1};
  auto Q = [&](double t, double drive) {
    VecX out = VecX::Zero(m.ngc());
    add_tire_forces(m, set, t, s.q, s.v, VecX(), drive, driven, out);
    return out;
  };
  const VecX base = Q(0.0, 0.0);
  // Drive 100 N → 100·R = 30 N m about the spin axis (body y, identity pose) on the wheel, the
  // reaction on the carrier; the contact force is unchanged. Sums of O(100) values: 1e-12.
  const VecX drive = Q(0.0, 100.0) - base;
  EXPECT_NEAR(drive(6 * wheel + 4), 30.0, 1e-12);
  EXPECT_NEAR(drive(6 * carrier + 4), -30.0, 1e-12);
  EXPECT_NEAR(drive.norm(), std::sqrt(2.0) * 30.0, 1e-12);
  // Brake at t = 0.5: 200 N m against the relative spin Ω = 1 rad/s, blended by tanh(Ω/0.5).
  const VecX brake = Q(0.5, 0.0) - base;
  EXPECT_NEAR(brake(6 * wheel + 4), -200.0 * std::tanh(2.0), 1e-12);
  EXPECT_NEAR(brake(6 * carrier + 4), 200.0 * std::tanh(2.0), 1e-12);
  EXPECT_NEAR(brake.norm(), std::sqrt(2.0) * 200.0 * std::tanh(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(set.brake_at(0.25), 100.0);
  EXPECT_DOUBLE_EQ(set.brake_at(3.0), 400.0);
}

TEST(Tires, LawGroupsAndBrakesAreCheckedAgainstTheWheels) {
  // UA on a tyre without <ua>; a pure-lateral law on a spinning wheel without <longitudinal>;
  // brakes on a model whose wheels do not spin.
  const Model welded = test::build(wheel_model());
  try {
    tire_set(welded, "ua");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs <ua calpha=\"...\"/> for the ua tyre model"), std::string::npos) << e.what();
  }
  const Model spinning = test::build(spinning_wheel_model());
  EXPECT_NO_THROW(tire_set(spinning, "linear"));  // its <longitudinal> is there
  const Model no_long = test::build([] {
    std::string xml = spinning_wheel_model();
    xml.erase(xml.find("    <longitudinal"), std::string("    <longitudinal stiffness=\"100000\" mu=\"1.2\"/>\n").size());
    return xml;
  }());
  EXPECT_THROW(tire_set(no_long, "bilinear"), InputError);
  EXPECT_NO_THROW(tire_set(no_long, "fiala"));  // Fiala has its own F_x
  TireSettings braked;
  braked.model = "fiala";
  braked.brake_torque = {{0.0, 100.0}};
  try {
    make_tire_set(welded, braked);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs spinning wheels"), std::string::npos) << e.what();
  }
}

TEST(Tires, LateralRelaxationFollowsTheFirstOrderResponse) {
  // σ α̇′ + |V_x| α′ = |V_x| α at constant V_x = 10 m/s and α = atan(0.02), α′(0) = 0:
  // α′(t) = α (1 − exp(−V_x t/σ)), σ = 0.5 m (time constant 0.05 s).
  const Model m = test::build(spinning_wheel_model(0.5));
  Effects e;
  e.tires = tire_set(m, "ua");
  ASSERT_EQ(e.aux_size(), 1);
  ASSERT_EQ(e.tires->units[0].relaxation_state, 0);
  const SpinState s = spin_state(m, Vec3(0, 0, 0.28), Vec3(10, 0.2, 0), 10.0 / 0.28);
  const double alpha = std::atan(0.02), tau = 0.5 / 10.0;
  VecX z = VecX::Zero(1), zdot, k1, k2, k3, k4;
  auto f = [&](const VecX& zz) {
    VecX out;
    aux_derivative(e, s.q, s.v, zz, out);
    return out;
  };
  const double h = 1e-3;  // RK4 at h/τ = 0.02: global error ~ (h/τ)⁴/120·α ≈ 1e-11 α
  for (int i = 1; i <= 200; ++i) {
    k1 = f(z);
    k2 = f(z + 0.5 * h * k1);
    k3 = f(z + 0.5 * h * k2);
    k4 = f(z + h * k3);
    z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (i % 20 == 0) {
      const double t = i * h;
      EXPECT_NEAR(z(0), alpha * (1 - std::exp(-t / tau)), 1e-9 * alpha) << "t = " << t;
      // The law sees α′; the kinematic α is reported unchanged.
      const TireContact c = tire_contact(m, *e.tires, 0, s.q, s.v, 0.0, &z);
      EXPECT_EQ(c.alpha_law, z(0));
      EXPECT_NEAR(c.alpha, alpha, 1e-15);
      EXPECT_EQ(c.force.fy, tire_force(TireModel::UA, e.tires->units[0].params, c.fz, z(0), c.kappa).fy);
    }
  }
  // Without a relaxation length there is no state and the law takes α itself.
  Effects plain;
  plain.tires = tire_set(test::build(spinning_wheel_model(0.0)), "ua");
  EXPECT_EQ(plain.aux_size(), 0);
  // Nor with the scene's tires.relaxation = false.
  TireSettings off;
  off.model = "ua";
  off.relaxation = false;
  Effects unrelaxed;
  unrelaxed.tires = make_tire_set(m, off);
  EXPECT_EQ(unrelaxed.aux_size(), 0);
  EXPECT_EQ(tire_contact(m, *unrelaxed.tires, 0, s.q, s.v, 0.0, &z).alpha_law, tire_contact(m, *unrelaxed.tires, 0, s.q, s.v, 0.0).alpha);
}


// ---------------------------------------------------------------------------------------------
// 5. Static equilibrium

// A mass m = 2 kg on a vertical prismatic joint (coordinate x = height of its COM), a spring to
// the ground origin of stiffness k = 2000 N/m and free length 0.5 m (plus a damper, which the
// static effects drop): the spring carries the weight at x* = L0 − m g / k.
const std::string kSpringColumn = test::robot(R"(  <link name="ground"/>
  <link name="mass"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="ground"/><child link="mass"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <spring_damper name="s" stiffness="2000" damping="30" free_length="0.5">
    <predecessor link="ground"/>
    <successor link="mass"/>
  </spring_damper>
)");

TEST(Equilibrium, SpringColumnSettlesAtTheAnalyticHeight) {
  const Model m = test::build(kSpringColumn);
  Scene s = scene_with({"gravity", "springs", "dampers"});
  s.gravity = Vec3(0, 0, -9.81);
  const Effects rest = static_effects(make_effects(m, s));
  VecX q = forward_kinematics(m, {{"lift", 0.6}});  // 0.11 m above the answer
  EquilibriumOptions o;
  const EquilibriumResult r = solve_equilibrium(m, rest, q, {}, o);
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.force_residual, o.force_tolerance);
  EXPECT_LE(r.constraint_residual, o.constraint_tolerance);
  EXPECT_LE(r.iterations, 10) << "a linear spring: Newton needs a step or two";
  const double x_star = 0.5 - 2 * 9.81 / 2000;
  // The residual force ≤ 1e-6 N leaves |x − x*| ≤ 1e-6 / k = 5e-10 m < 1e-9.
  EXPECT_NEAR(joint_coordinate(m, 0, q, kNaN), x_star, 1e-9);
  EXPECT_NEAR(body_position(q, 0).z(), x_star, 1e-9);
  std::printf("[measured] spring column: |x - x*| = %.3g m after %d iterations (force residual %.3g N)\n",
              std::abs(joint_coordinate(m, 0, q, kNaN) - x_star), r.iterations, r.force_residual);
}

// A carriage on a horizontal prismatic joint (neutral along x: nothing acts along it) carrying a
// 2 kg mass on a vertical spring (k = 2000 N/m, free length 0.5 m).
Model carriage_with_spring_column() {
  return test::build(test::robot(R"(  <link name="ground"/>
  <link name="carriage"><inertial><mass value="5"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="mass"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="track" type="prismatic"><parent link="ground"/><child link="carriage"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <joint name="lift" type="prismatic"><parent link="carriage"/><child link="mass"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <spring_damper name="s" stiffness="2000" free_length="0.5">
    <predecessor link="carriage"/>
    <successor link="mass"/>
  </spring_damper>
)"));
}

// Holds the carriage's x at `target`.
HeldScalar carriage_x(const Model& m, double target) {
  const int carriage = m.find_body("carriage"), n = m.ngc();
  return {"carriage x",
          [carriage, n](const VecX& qq, Eigen::Matrix<double, 1, Eigen::Dynamic>* g) {
            if (g) {
              g->setZero(n);
              (*g)(6 * carriage) = 1.0;
            }
            return body_position(qq, carriage).x();
          },
          target};
}

TEST(Equilibrium, HeldScalarKeepsItsTarget) {
  // A carriage on a horizontal prismatic joint (neutral along x: nothing acts along it) carries the
  // spring column. Holding the carriage's x at 0.3 (started at 0.1) makes the equilibrium unique;
  // the column still settles at L0 − m g / k above the carriage. Held twice (two identical rows),
  // the Newton system is singular but consistent, and each step must still solve it: the same
  // equilibrium.
  const Model m = carriage_with_spring_column();
  Scene s = scene_with({"gravity", "springs"});
  s.gravity = Vec3(0, 0, -9.81);
  const Effects rest = static_effects(make_effects(m, s));
  const int carriage = m.find_body("carriage");
  ASSERT_GE(carriage, 0);
  const HeldScalar x = carriage_x(m, 0.3);
  for (const std::vector<HeldScalar>& held : {std::vector<HeldScalar>{x}, std::vector<HeldScalar>{x, x}}) {
    VecX q = forward_kinematics(m, {{"track", 0.1}, {"lift", 0.6}});
    const EquilibriumResult r = solve_equilibrium(m, rest, q, held, EquilibriumOptions{});
    EXPECT_TRUE(r.converged) << held.size() << " held";
    // The held row is enforced like Φ, to constraint_tolerance (1e-10).
    EXPECT_NEAR(body_position(q, carriage).x(), 0.3, 1e-10) << held.size() << " held";
    // As above: residual ≤ 1e-6 N over k = 2000 N/m.
    EXPECT_NEAR(joint_coordinate(m, m.find_joint("lift"), q, kNaN), 0.5 - 2 * 9.81 / 2000, 1e-9) << held.size() << " held";
  }
}

// The Newton step's solver on both of its branches. A well-conditioned random system (N = 200):
// partial pivoting's answer, with the backward error of a stable solve (γ_N ‖K‖ ‖d‖, the bound the
// check uses before its growth allowance). Wilkinson's matrix (1 on the diagonal, −1 below it, 1
// in the last column; N = 60), on which partial pivoting's growth is 2^(N−1) (Higham, §9.4): its
// answer errs by O(1) and the check turns to full pivoting, which recovers x to rounding.
TEST(Equilibrium, DenseStepIsPartialPivotingUnlessItsBackwardErrorIsTooLarge) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 200;
  MatX K(n, n);
  VecX rhs(n);
  for (int i = 0; i < n; ++i) {
    rhs(i) = u(rng);
    for (int j = 0; j < n; ++j) K(i, j) = u(rng) + (i == j ? 4.0 : 0.0);
  }
  const VecX d = solve_dense_checked(K, rhs);
  EXPECT_EQ(d, VecX(K.partialPivLu().solve(rhs)));
  EXPECT_LE((K * d - rhs).cwiseAbs().maxCoeff(),
            numerics::gamma(n) * K.cwiseAbs().rowwise().sum().maxCoeff() * d.cwiseAbs().maxCoeff());

  const int w = 60;
  MatX W = MatX::Identity(w, w);
  for (int i = 0; i < w; ++i) {
    for (int j = 0; j < i; ++j) W(i, j) = -1.0;
    W(i, w - 1) = 1.0;
  }
  const VecX x_true = VecX::LinSpaced(w, 1.0, 2.0);
  const VecX b = W * x_true;
  EXPECT_GT((VecX(W.partialPivLu().solve(b)) - x_true).cwiseAbs().maxCoeff(), 1.0);  // the growth's damage
  // Full pivoting's growth here is small: x to a few hundred roundings of its size (measured 1.2e-14).
  EXPECT_LE((solve_dense_checked(W, b) - x_true).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Equilibrium, WheelSettlesOnItsTyreSpring) {
  // A 20 kg wheel on a vertical prismatic joint rests on its tyre: δ* = m g / k_z.
  const std::string xml = test::robot(R"(  <link name="world"/>
  <link name="wheel"><inertial><mass value="20"/><inertia ixx="0.5" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.5"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="world"/><child link="wheel"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
  <tire name="w" link="wheel" radius="0.3">
    <vertical stiffness="200000" damping="1000"/>
    <cornering nominal_load="3000" c1="80000" c2="150000"/>
  </tire>
)");
  const Model m = test::build(xml);
  Scene s = scene_with({"gravity", "tires"});
  s.gravity = Vec3(0, 0, -9.81);
  s.tires.model = "linear";
  const Effects rest = static_effects(make_effects(m, s));
  ASSERT_TRUE(rest.tires.has_value());
  VecX q = forward_kinematics(m, {{"lift", 0.29}});
  const EquilibriumResult r = solve_equilibrium(m, rest, q, {}, EquilibriumOptions{});
  EXPECT_TRUE(r.converged);
  // Residual ≤ 1e-6 N over k_z = 2e5 N/m: 5e-12 m.
  EXPECT_NEAR(0.3 - body_position(q, 0).z(), 20 * 9.81 / 200000, 1e-10);
}

// ---------------------------------------------------------------------------------------------
// 6. static_effects

TEST(Equilibrium, StaticEffectsDropWhatNeedsMotionAndKeepTheSprings) {
  Effects e;
  e.gravity = true;
  e.g = Vec3(0, 0, -9.81);
  e.springs = e.dampers = e.joint_damping = e.bumpstops = e.antiroll = true;
  e.antiroll_offsets = {0.01};
  e.damped_joints = {0, 1};
  e.loads.push_back(JointLoad{0, 3.0, {}});
  e.tires = TireSet{};
  e.tires->units.resize(2);
  e.speed_control = SpeedController{};
  e.aero = AeroDrag{};
  const Effects s = static_effects(e);
  EXPECT_FALSE(s.dampers);
  EXPECT_FALSE(s.joint_damping);
  EXPECT_TRUE(s.damped_joints.empty());
  EXPECT_TRUE(s.loads.empty());
  EXPECT_FALSE(s.speed_control.has_value());
  EXPECT_FALSE(s.aero.has_value());
  EXPECT_EQ(s.aux_size(), 0);
  EXPECT_TRUE(s.gravity);
  EXPECT_EQ(s.g, e.g);
  EXPECT_TRUE(s.springs);
  EXPECT_TRUE(s.bumpstops);
  EXPECT_TRUE(s.antiroll);
  EXPECT_EQ(s.antiroll_offsets, e.antiroll_offsets);
  ASSERT_TRUE(s.tires.has_value());
  EXPECT_EQ(s.tires->units.size(), 2u);
}

}  // namespace
}  // namespace loopsim
