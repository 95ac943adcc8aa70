// Constraint terms: Φ(q) and its Jacobian Φ_q for every primitive (DESIGN.md §3).
//
// Φ_q is taken with respect to the position increments of DESIGN.md §2, per body (δr, δθ) with δθ
// in body axes (q ← q ⊞ δq, apply_increment), so that Φ̇ = Φ_q v for the velocity coordinates
// v = (ṙ, ω'). Per body b with rotation A_b, a body-fixed point s and vector a have
//   ∂(r + A s)/∂(δr, δθ) = [ I  −A [s]× ],      ∂(A a)/∂δθ = −A [a]×,
// and every primitive row is a dot product of such quantities:
//   point:      d = r_j + A_j s_j − r_i − A_i s_i                            (3 rows)
//   dot-1:      (A_i a_i)·(A_j a_j)                                            (1 row)
//   dot-2:      (A_i a_i)·d                                                    (1 row)
//   distance:   (d·d − L²) / (2L)   (≈ |d| − L near the manifold, in metres)   (1 row)
//   coordinate: q_f − ratio·q_l − offset, q = joint angle atan2(h_p·(f_p×f_s), f_p·f_s) or
//               translation h_p·(o_s − o_p) of a tree joint                   (1 row)
// The Jacobian is a row-major sparse matrix whose pattern (Model::row_ptr/row_bodies, 6 columns
// per body) is fixed by the model: make_constraint_jacobian() builds it once, evaluation only
// overwrites its values.
#pragma once

#include <Eigen/SparseCore>
#include <vector>

#include "model/model.hpp"
#include "model/state.hpp"

namespace loopsim {

using RowSparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;

// Φ_q (ncn × 6·nb) with the model's pattern and zero values.
RowSparse make_constraint_jacobian(const Model& model);

// The prescribed motion f(t), ḟ(t), f̈(t) of one driver row at the time of evaluation.
struct DriverMotion {
  double value = 0.0, rate = 0.0, accel = 0.0;
};

// Scratch for evaluation: joint-angle references that unwrap revolute coordinates across ±π
// (coupling rows of joints that turn more than half a revolution), and the drivers' motion at the
// current time (set by set_driver_motion, effects.hpp; zero — the joint held at its zero — until).
struct ConstraintWorkspace {
  std::vector<double> angle_reference;  // per joint; NaN until first evaluated
  std::vector<DriverMotion> drivers;    // per Model::drivers
  std::vector<Mat3> rotation;           // scratch: the bodies' rotations at the q being evaluated
  explicit ConstraintWorkspace(const Model& model);
};

// Φ(q, t) into phi (ncn); Φ_q into jac when given (jac must come from make_constraint_jacobian).
// Driver rows are q(joint) − f(t), with f from ws.drivers.
void evaluate_constraints(const Model& model, const VecX& q, ConstraintWorkspace& ws, VecX& phi, RowSparse* jac);

// The rounding floor of Φ(q, t) as evaluated here, per row: an upper bound on |fl(Φ_r) − Φ_r|
// (γ_k times the magnitudes that enter the row, numerics.hpp), so that no iteration can be asked
// to push |Φ_r| below it. Per primitive, k counts the rounded operations: the rotation matrix of a
// normalized quaternion (10), A·s (3), the sum of four vectors (3) for a point row (16); a body
// vector A·a (13) per factor and the dot product (3) for dot-1 (29) and dot-2 (13 + 16 + 3 = 32);
// distance (≈ |d| − L): the point difference (16), and d·d − L² relative to L (5); a joint coordinate:
// atan2 of two dot products of body vectors (32 on |θ| + 1 rad) or a dot-2 (prismatic). Positions
// are also stored rounded, u·|r|, which the point magnitudes include.
void evaluate_constraint_rounding(const Model& model, const VecX& q, const ConstraintWorkspace& ws, VecX& floor);

// ν = −Φ_t (ncn): the right-hand side of the velocity equations Φ_q v = ν; ḟ(t) on driver rows,
// zero on the scleronomic ones.
void evaluate_velocity_rhs(const Model& model, const ConstraintWorkspace& ws, VecX& nu);

// γ (ncn) of Eq. 23: Φ_q v̇ = γ, γ = −(d/dt Φ_q) v for the scleronomic rows here. For a body
// point P = r + A s and vector u = A a moving with (ṙ, ω'), ω = A ω' in the world:
//   Ṗ = ṙ + ω × (A s),  u̇ = ω × u,   and the velocity-only parts of P̈ and ü are ω × (ω × A s)
//   and ω × (ω × u). Each primitive's γ is minus the velocity-only part of its second derivative:
//   point −(ω_j×(ω_j×A_j s_j) − ω_i×(ω_i×A_i s_i)), dot-1 −(ü_i,e·u_j + 2 u̇_i·u̇_j + u_i·ü_j,e),
//   dot-2 −(ü_i,e·d + 2 u̇_i·ḋ + u_i·d̈_e), distance −(ḋ·ḋ + d·d̈_e)/L, coordinate −q̈_e, and
//   driver −q̈_e + f̈(t) (rheonomic: Φ_q v̇ = −(Φ_q v)_q v − Φ_tt, with Φ_qt = 0 for q − f(t)).
void evaluate_gamma(const Model& model, const VecX& q, const VecX& v, ConstraintWorkspace& ws, VecX& gamma);

// Rate and velocity-only acceleration part of a joint's scalar coordinate: q̇ = g·v and
// q̈ = g·v̇ + accel_extra.
struct CoordinateRates {
  double value = 0.0, rate = 0.0, accel_extra = 0.0;
};
CoordinateRates joint_coordinate_rates(const Model& model, int joint, const VecX& q, const VecX& v, double reference);

// The scalar coordinate of a tree joint with one (revolute angle, prismatic translation) at q, and
// its gradient with respect to the increments of body_p (g_p) and body_s (g_s).
double joint_coordinate(const Model& model, int joint, const VecX& q, double reference,
                        Eigen::Matrix<double, 1, 6>* g_p = nullptr, Eigen::Matrix<double, 1, 6>* g_s = nullptr);

}  // namespace loopsim
