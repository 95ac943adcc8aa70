// The K&C rig (vehicle/kc_rig.hpp) on the 18-body vehicle, against the figures that
// ../shared/vehicle/vehicle-data.md §4, §6 derives from the hardpoints (quoted here, with the
// number of digits the data gives: the tolerance is half a unit of its last digit unless a comment
// says otherwise), and against the rig's own physics: a force measured through the pads'
// multipliers must equal the one kinematics and the element's law predict.
#include <gtest/gtest.h>

#include <cmath>

#include "parse/urdf.hpp"
#include "test_util.hpp"
#include "vehicle/kc_rig.hpp"

namespace loopsim {
namespace {

const Model& vehicle() {
  static const Model m = [] {
    Diagnostics d;
    return load_model(test::models("vehicle/vehicle_18.urdf"), {}, d);
  }();
  return m;
}

KcReport rig(const std::string& axle) {
  KcOptions o;
  o.axle = axle;
  o.events = {"roll"};
  o.points = 3;
  return run_kc(vehicle(), o);
}

const KcReport& front() {
  static const KcReport r = rig("front");
  return r;
}
const KcReport& rear() {
  static const KcReport r = rig("rear");
  return r;
}

TEST(KcRig, FrontKinematicsMatchTheData) {
  const KcReport& f = front();
  EXPECT_NEAR(f.figure("motion_ratio.fl_strut"), 0.9915, 0.5e-4);   // §4.1 strut/spring motion ratio
  EXPECT_NEAR(f.figure("motion_ratio.front_arb"), 0.473, 0.5e-3);   // §4.1 ARB droplink ratio
  EXPECT_NEAR(f.figure("roll_centre_height_m"), 0.003, 0.5e-3);     // §4.1 kinematic roll centre ≈ 0.003 m
  EXPECT_NEAR(f.figure("bump_camber_deg_per_m"), -9.7, 0.05);       // §4.1 ≈ −9.7 °/m
  EXPECT_NEAR(f.figure("bump_steer_deg_per_m"), -21.8, 0.05);       // §4.1 +21.8 °/m toe-out = −21.8 toe-in
  EXPECT_NEAR(f.figure("roll_steer_rad_per_rad"), -0.285, 0.5e-3);  // §4.1 ≈ −0.285 rad/rad (understeer)
  for (const char* side : {"left", "right"}) {
    SCOPED_TRACE(side);
    const std::string s = side;
    EXPECT_NEAR(f.figure(s + ".kingpin_inclination_deg"), 12.0, 0.05);  // §4.1 12.0°
    EXPECT_NEAR(f.figure(s + ".caster_deg"), 11.0, 0.05);               // §4.1 11.0°
    EXPECT_NEAR(f.figure(s + ".mechanical_trail_m"), 0.070, 0.5e-3);    // §4.1 0.070 m
    // §4.1's 0.042 m is measured at the wheel centre's ground projection; the contact centre of
    // the −2° cambered wheel lies 0.3186·sin 2° = 0.011 m further out (ISO 8855's scrub radius).
    EXPECT_NEAR(f.figure(s + ".scrub_radius_at_wheel_centre_m"), 0.042, 0.5e-3);
    EXPECT_NEAR(f.figure(s + ".scrub_radius_m") - f.figure(s + ".scrub_radius_at_wheel_centre_m"), 0.3186 * std::sin(2.0 * M_PI / 180),
                1e-4);  // the tyre is not deflected in the rig: the unloaded radius
  }
}

TEST(KcRig, RearKinematicsMatchTheData) {
  const KcReport& r = rear();
  EXPECT_NEAR(r.figure("roll_centre_height_m"), 0.033, 0.5e-3);  // §4.2 ≈ 0.033 m
  EXPECT_NEAR(r.figure("bump_camber_deg_per_m"), -30.0, 0.5);    // §4.2 ≈ −30 °/m (two digits)
  EXPECT_NEAR(r.figure("bump_steer_deg_per_m"), 2.3, 0.05);      // §4.2 −2.3 °/m toe-out = toe-in in jounce
  EXPECT_NEAR(r.figure("roll_steer_rad_per_rad"), 0.03, 0.005);  // §4.2 +0.03 rad/rad (one digit)
  EXPECT_TRUE(std::isnan(r.figure("left.caster_deg"))) << "no driver steers the rear axle";
  // §4.2's ratios 0.5954 / 0.6637 / 0.6206 are those of a radius link that does not turn about its
  // own line; its universal joint at TL_C makes it turn. models/vehicle/generate.py derives them
  // for the mechanism modelled by a first-order velocity analysis of the hardpoints (a linear
  // solve, independent of the rig's Newton solves and differences): 0.6120 / 0.6738 / 0.6383, and
  // reproduces the data's values with the turn left out. Half a unit of the 4th digit.
  for (const char* side : {"rl", "rr"}) {
    SCOPED_TRACE(side);
    const std::string s = side;
    EXPECT_NEAR(r.figure("motion_ratio." + s + "_spring"), 0.6120, 0.5e-4);
    EXPECT_NEAR(r.figure("motion_ratio." + s + "_damper"), 0.6738, 0.5e-4);
  }
  EXPECT_NEAR(r.figure("motion_ratio.rear_arb"), 0.6383, 0.5e-4);
}

double stiffness_of_bar(const std::string& name) {
  for (const AntiRollBar& b : vehicle().antiroll_bars)
    if (b.name == name) return b.stiffness;
  ADD_FAILURE() << "no bar " << name;
  return NAN;
}

double stiffness_of_spring(const std::string& name) {
  for (const SpringDamper& s : vehicle().spring_dampers)
    if (s.name == name) return s.stiffness;
  ADD_FAILURE() << "no spring " << name;
  return NAN;
}

// The pads' forces are multipliers of the equilibrium; the bar's law is F = k (Δ_L − Δ_R) with
// Δ = MR·z at each end: in roll its share must be k·MR²·t² (MR measured kinematically), and the
// springs' share the parallel-travel wheel rate times t²/2 (a second, independent solve). Both
// hold to the rig's finite-difference accuracy (±1 mm and ±0.05° central differences of smooth
// functions: relative errors ~1e-6).
TEST(KcRig, RollStiffnessIsTheWheelRateAndTheBarLaw) {
  for (const auto* rep : {&front(), &rear()}) {
    SCOPED_TRACE(rep->axle);
    const double t = rep->track;
    const std::string bar = rep->axle == "front" ? "front_arb" : "rear_arb";
    const double k_bar = stiffness_of_bar(bar);
    const double mr = rep->figure("motion_ratio." + bar);
    EXPECT_NEAR(rep->figure("roll_stiffness_bars_N_m_per_rad") / (k_bar * mr * mr * t * t), 1.0, 1e-4);
    EXPECT_NEAR(rep->figure("roll_stiffness_springs_N_m_per_rad") / (rep->figure("wheel_rate_N_per_m") * t * t / 2), 1.0, 1e-4);
  }
}

// §6 gives the bars' roll stiffness as 41.5 kN·m/rad front (k_eq·0.473²·t²) and 49.9 rear (the
// E90 bar): the model's bars give them. The springs' preload carries the sprung corner loads of
// §3 (3 556 N front through the strut's 0.9915, 3 518 N rear). The springs' roll share differs from
// §6 by the preload: the wheel rate is k·MR² + F·dMR/dz, and §6 keeps only k·MR² (29 266 N/m
// front, 11 995 rear). The preload term is measured here: it is what makes the model's front
// stiffer and its rear softer than the data.
TEST(KcRig, BarsAndCornerLoadsMatchTheDataAndThePreloadTermIsWhatSeparatesTheSprings) {
  EXPECT_NEAR(front().figure("roll_stiffness_bars_N_m_per_rad"), 41.5e3, 0.05e3);
  EXPECT_NEAR(rear().figure("roll_stiffness_bars_N_m_per_rad"), 49.9e3, 0.05e3);
  EXPECT_NEAR(front().figure("sprung_corner_load_N"), 3556, 1.0);  // 3 556 N and the 3 587 N preload: each to ±0.5 N
  EXPECT_NEAR(rear().figure("sprung_corner_load_N"), 3518, 0.5);
  const double k_mr2_front = 29770 * 0.99147 * 0.99147;
  const double preload_term_front = front().figure("wheel_rate_N_per_m") - k_mr2_front;
  EXPECT_GT(preload_term_front, 0.05 * k_mr2_front) << "front: the strut's motion ratio grows in jounce";
  const double mr_rear = rear().figure("motion_ratio.rl_spring");
  const double k_mr2_rear = stiffness_of_spring("rl_spring") * mr_rear * mr_rear;
  EXPECT_NEAR(k_mr2_rear, 11995, 0.5);
  EXPECT_LT(rear().figure("wheel_rate_N_per_m") - k_mr2_rear, -0.05 * k_mr2_rear) << "rear: the spring's motion ratio falls in jounce";
}

TEST(KcRig, SymmetricAndSteeredOnlyWhereADriverSteers) {
  const KcReport& f = front();
  EXPECT_NEAR(f.figure("left.kingpin_inclination_deg"), f.figure("right.kingpin_inclination_deg"), 1e-6);
  EXPECT_NEAR(f.figure("motion_ratio.fl_strut"), f.figure("motion_ratio.fr_strut"), 1e-9);
  const KcTable& roll = f.tables.at(0);
  const auto m = roll.column("roll_moment_N_m");
  EXPECT_NEAR(m[0], -m[2], 1e-6 * std::abs(m[2])) << "the roll moment is odd in the roll angle";
}

TEST(KcRig, BadRequestsAreInputErrors) {
  KcOptions o;
  o.axle = "middle";
  EXPECT_THROW(run_kc(vehicle(), o), InputError);
  o.axle = "front";
  o.chassis = "nothing";
  EXPECT_THROW(run_kc(vehicle(), o), InputError);
  o.chassis = "chassis";
  o.points = 4;
  EXPECT_THROW(run_kc(vehicle(), o), InputError);
  // Ranges a decade off or not numbers: refused up front (NaN reached the solver and came back
  // as "did not converge in 0 Newton steps").
  o.points = 3;
  for (double travel : {std::nan(""), -0.05, 0.0}) {
    o.travel = travel;
    EXPECT_THROW(run_kc(vehicle(), o), InputError) << travel;
  }
  o.travel = 0.05;
  o.roll_deg = 90;
  EXPECT_THROW(run_kc(vehicle(), o), InputError);
  // Out of the suspension's reach: exit 1 (not an input error), naming the point and why.
  o.roll_deg = 3;
  o.travel = 0.5;
  o.events = {"parallel"};
  try {
    run_kc(vehicle(), o);
    FAIL() << "0.5 m of wheel travel converged";
  } catch (const InputError&) {
    FAIL() << "a reachable-looking range is not an input error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'parallel at travel_m = -0.500000'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot reach"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace loopsim
