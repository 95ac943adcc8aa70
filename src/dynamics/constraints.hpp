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
  explicit ConstraintWorkspace(const Model& model);
};

// Φ(q, t) into phi (ncn); Φ_q into jac when given (jac must come from make_constraint_jacobian).
// Driver rows are q(joint) − f(t), with f from ws.drivers.
void evaluate_constraints(const Model& model, const VecX& q, ConstraintWorkspace& ws, VecX& phi, RowSparse* jac);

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
