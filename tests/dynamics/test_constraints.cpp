// Φ vanishes at consistent poses for every joint type, and Φ_q agrees with finite differences.
#include <gtest/gtest.h>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/perturbation.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

Mat3 random_rotation(Perturbation& rng) {
  const Vec3 v(rng.uniform(), rng.uniform(), rng.uniform());
  return Eigen::AngleAxisd(3.0 * v.norm(), v.normalized()).toRotationMatrix();
}
Vec3 random_vector(Perturbation& rng, double scale) { return scale * Vec3(rng.uniform(), rng.uniform(), rng.uniform()); }
Transform random_pose(Perturbation& rng) { return {random_rotation(rng), random_vector(rng, 1.0)}; }

LinkSpec massive(const std::string& name, Perturbation& rng) {
  LinkSpec l;
  l.name = name;
  InertialSpec in;
  in.X_LI = random_pose(rng);  // COM away from the link frame, turned: exercises X_BL
  in.mass = 1.0;
  in.inertia = Vec3(0.2, 0.3, 0.4).asDiagonal();
  l.inertial = in;
  return l;
}

// The relative motion a loop of this type allows, at random values.
Transform allowed_motion(JointType t, const Vec3& a1, const Vec3& a2, double L, Perturbation& rng) {
  const double th = 2.0 * rng.uniform(), s = rng.uniform();
  const Mat3 Rot = Eigen::AngleAxisd(th, a1).toRotationMatrix();
  const Vec3 in_plane = any_perpendicular(a1) * rng.uniform() + a1.cross(any_perpendicular(a1)) * rng.uniform();
  switch (t) {
    case JointType::Revolute: case JointType::Continuous: return {Rot, Vec3::Zero()};
    case JointType::Prismatic: return {Mat3::Identity(), s * a1};
    case JointType::Cylindrical: return {Rot, s * a1};
    case JointType::Planar: return {Rot, in_plane};
    case JointType::Spherical: return {random_rotation(rng), Vec3::Zero()};
    case JointType::Universal: return {Rot * Eigen::AngleAxisd(2.0 * rng.uniform(), a2).toRotationMatrix(), Vec3::Zero()};
    case JointType::Fixed: return {};
    case JointType::Distance: return {random_rotation(rng), L * random_vector(rng, 1.0).normalized()};
    case JointType::RevoluteSpherical: return {random_rotation(rng), L * (Rot * any_perpendicular(a1).normalized())};
    case JointType::Floating: return {random_rotation(rng), random_vector(rng, 1.0)};
  }
  return {};
}

struct TwoBodies {
  Model model;
  VecX q;
};

// Two free bodies P and S and one loop of type t between them, posed so that the loop holds.
TwoBodies consistent_pair(JointType t, std::uint64_t seed) {
  Perturbation rng(seed);
  RobotSpec spec;
  spec.name = "pair";
  spec.file = "pair";
  spec.links.push_back(LinkSpec{"ground", {}, {}, {}, {}});
  spec.links.push_back(massive("P", rng));
  spec.links.push_back(massive("S", rng));
  for (const char* child : {"P", "S"}) {
    JointSpec j;
    j.name = std::string("free_") + child;
    j.type = JointType::Floating;
    j.parent = "ground";
    j.child = child;
    spec.joints.push_back(j);
  }
  const Transform X_WP = random_pose(rng), X_WS = random_pose(rng);
  JointSpec loop;
  loop.name = "loop";
  loop.is_loop = true;
  loop.type = t;
  loop.parent = "P";
  loop.child = "S";
  loop.X_PJ = random_pose(rng);
  loop.axis = random_vector(rng, 1.0).normalized();
  loop.axis2 = loop.axis.cross(random_vector(rng, 1.0)).normalized();
  loop.length = 0.7;
  const Transform M = allowed_motion(t, loop.axis, *loop.axis2, loop.length, rng);
  loop.X_CJ = X_WS.inverse() * X_WP * loop.X_PJ * M;
  spec.loops.push_back(loop);
  Diagnostics d;
  TwoBodies out{build_model(spec, d), VecX()};
  out.q.resize(out.model.nq());
  for (int b = 0; b < 2; ++b) {
    const int l = out.model.find_link(out.model.bodies[b].name);
    set_body_pose(out.q, b, (b == 0 ? X_WP : X_WS) * out.model.links[l].X_BL.inverse());
  }
  return out;
}

const JointType kLoopTypes[] = {JointType::Revolute,  JointType::Continuous, JointType::Prismatic,
                                JointType::Fixed,     JointType::Planar,     JointType::Spherical,
                                JointType::Universal, JointType::Cylindrical, JointType::Distance,
                                JointType::RevoluteSpherical};

TEST(Constraints, PhiVanishesAtConsistentPosesForEveryType) {
  for (JointType t : kLoopTypes)
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      SCOPED_TRACE(std::string(to_string(t)) + " seed " + std::to_string(seed));
      const TwoBodies p = consistent_pair(t, seed);
      EXPECT_EQ(p.model.ncn(), constraint_rows(t));
      ConstraintWorkspace ws(p.model);
      VecX phi;
      evaluate_constraints(p.model, p.q, ws, phi, nullptr);
      // Poses are O(1) m, built from a few compositions of rotations: rounding leaves ~10 ε.
      EXPECT_LT(phi.cwiseAbs().maxCoeff(), 1e-14);
    }
}

TEST(Constraints, PhiDoesNotVanishWhenTheMotionIsNotAllowed) {
  // The converse: moving S off the allowed motion (a small rigid displacement) violates every type
  // but the floating one. Guards against rows that are identically zero.
  for (JointType t : kLoopTypes) {
    SCOPED_TRACE(to_string(t));
    TwoBodies p = consistent_pair(t, 11);
    VecX dq = VecX::Zero(12);
    dq.tail<6>() << 0.01, -0.02, 0.015, 0.02, 0.01, -0.03;
    apply_increment(p.q, dq);
    ConstraintWorkspace ws(p.model);
    VecX phi;
    evaluate_constraints(p.model, p.q, ws, phi, nullptr);
    EXPECT_GT(phi.cwiseAbs().maxCoeff(), 1e-4);
  }
}

// Central differences along each increment direction: truncation h²/6·|Φ'''| ~ 1e-13 and rounding
// ε/h ~ 1e-10 for O(1) geometry, so 1e-8 is a safe bound that still catches any wrong term (which
// would be O(1)).
void expect_jacobian_matches_fd(const Model& m, const VecX& q) {
  ConstraintWorkspace ws(m);
  RowSparse J = make_constraint_jacobian(m);
  VecX phi, plus, minus;
  evaluate_constraints(m, q, ws, phi, &J);
  const MatX Jd(J);
  const double h = 1e-6;
  for (int c = 0; c < m.ngc(); ++c) {
    VecX dq = VecX::Zero(m.ngc());
    dq(c) = h;
    VecX qp = q, qm = q;
    apply_increment(qp, dq);
    apply_increment(qm, -dq);
    evaluate_constraints(m, qp, ws, plus, nullptr);
    evaluate_constraints(m, qm, ws, minus, nullptr);
    const VecX fd = (plus - minus) / (2 * h);
    for (int r = 0; r < m.ncn(); ++r) EXPECT_NEAR(Jd(r, c), fd(r), 1e-8) << m.row_labels[r] << ", column " << c;
  }
}

TEST(Constraints, JacobianMatchesFiniteDifferencesForEveryType) {
  for (JointType t : kLoopTypes) {
    SCOPED_TRACE(to_string(t));
    TwoBodies p = consistent_pair(t, 3);
    Perturbation rng(99);
    rng.apply(p.q, 2, 0.3, 0.3);  // off the manifold: the Jacobian must hold everywhere
    expect_jacobian_matches_fd(p.model, p.q);
  }
}

// γ = −(d/dt Φ_q) v along the motion with constant ṙ and ω' (q(t) = q ⊞ t·v exactly): central
// differences of Φ_q(q(t))·v with ε = 1e-6; same error budget as the Jacobian test.
void expect_gamma_matches_fd(const Model& m, const VecX& q, const VecX& v) {
  ConstraintWorkspace ws(m);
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
  const VecX fd = -(plus - minus) / (2 * eps);
  for (int r = 0; r < m.ncn(); ++r) EXPECT_NEAR(gamma(r), fd(r), 1e-7) << m.row_labels[r];
}

VecX random_velocity(int nb, std::uint64_t seed) {
  Perturbation rng(seed);
  VecX v(6 * nb);
  for (int i = 0; i < v.size(); ++i) v(i) = 2.0 * rng.uniform();
  return v;
}

TEST(Constraints, GammaMatchesFiniteDifferencesForEveryType) {
  for (JointType t : kLoopTypes) {
    SCOPED_TRACE(to_string(t));
    TwoBodies p = consistent_pair(t, 4);
    Perturbation rng(17);
    rng.apply(p.q, 2, 0.3, 0.3);
    expect_gamma_matches_fd(p.model, p.q, random_velocity(2, 23));
  }
}

TEST(Constraints, CouplingRowsAndTheirJacobian) {
  // Mimic (revolute on revolute) and a coupling of a prismatic joint to a revolute one, on
  // joints that share a parent body and ones that do not: up to four bodies in one row.
  const Model m = test::build(test::robot(
      "  <link name=\"base\"/>\n" + test::massive_link("a") + test::massive_link("b") + test::massive_link("c") +
      test::massive_link("d") +
      R"(  <joint name="ja" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <joint name="jb" type="continuous"><parent link="a"/><child link="b"/><origin xyz="1 0 0" rpy="0.3 0 0"/><axis xyz="0 1 1"/>
    <mimic joint="ja" multiplier="2.5" offset="0.2"/></joint>
  <joint name="jc" type="prismatic"><parent link="base"/><child link="c"/><origin xyz="0 1 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jd" type="continuous"><parent link="c"/><child link="d"/><origin xyz="0 0 1"/><axis xyz="1 0 0"/></joint>
  <coupling name="screw"><predecessor link="b"/><successor link="c"/><ratio value="0.1"/></coupling>
  <coupling name="belt"><predecessor link="d"/><successor link="a"/><ratio value="-0.5"/></coupling>
)"));
  ASSERT_EQ(m.couplings.size(), 3u);
  // jb = 2.5 ja + 0.2, jc = 0.1 jb, ja = −0.5 jd: consistent at ja = 0.4, jb = 1.2, jc = 0.12, jd = −0.8.
  VecX q = forward_kinematics(m, {{"ja", 0.4}, {"jb", 1.2}, {"jc", 0.12}, {"jd", -0.8}});
  ConstraintWorkspace ws(m);
  VecX phi;
  evaluate_constraints(m, q, ws, phi, nullptr);
  EXPECT_LT(phi.cwiseAbs().maxCoeff(), 1e-14);
  Perturbation rng(5);
  rng.apply(q, m.nb(), 0.2, 0.2);
  expect_jacobian_matches_fd(m, q);
  expect_gamma_matches_fd(m, q, random_velocity(m.nb(), 8));
  // The coordinate rate is the directional derivative of the coordinate (central differences).
  const VecX v = random_velocity(m.nb(), 9);
  for (int j = 0; j < 4; ++j) {
    const auto rates = joint_coordinate_rates(m, j, q, v, std::numeric_limits<double>::quiet_NaN());
    VecX qp = q, qm = q;
    apply_increment(qp, 1e-6 * v);
    apply_increment(qm, -1e-6 * v);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double fd = (joint_coordinate(m, j, qp, nan) - joint_coordinate(m, j, qm, nan)) / 2e-6;
    EXPECT_NEAR(rates.rate, fd, 1e-8) << m.joints[j].name;
  }
}

TEST(Constraints, JointAngleUnwrapsPastHalfATurn) {
  const Model m = test::build(test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") +
                                          "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/></joint>\n"));
  double reference = std::numeric_limits<double>::quiet_NaN();
  for (double angle = 0.0; angle < 20.0; angle += 0.5) {
    const double got = joint_coordinate(m, 0, forward_kinematics(m, {{"ja", angle}}), reference);
    EXPECT_NEAR(got, angle, 1e-12);
    reference = got;
  }
}

TEST(Constraints, JacobianPatternSkipsTheGround) {
  const TwoBodies p = consistent_pair(JointType::Revolute, 1);
  const RowSparse J = make_constraint_jacobian(p.model);
  EXPECT_EQ(J.nonZeros(), 5 * 12);
  const Model ground = test::build(test::robot("  <link name=\"base\"/>\n" + test::massive_link("a") +
                                               "  <joint name=\"ja\" type=\"continuous\"><parent link=\"base\"/><child link=\"a\"/></joint>\n"));
  EXPECT_EQ(make_constraint_jacobian(ground).nonZeros(), 5 * 6);
}

}  // namespace
}  // namespace loopsim
