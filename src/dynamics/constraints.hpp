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

// Scratch for evaluation: joint-angle references that unwrap revolute coordinates across ±π
// (coupling rows of joints that turn more than half a revolution).
struct ConstraintWorkspace {
  std::vector<double> angle_reference;  // per joint; NaN until first evaluated
  explicit ConstraintWorkspace(const Model& model);
};

// Φ(q) into phi (ncn); Φ_q into jac when given (jac must come from make_constraint_jacobian).
void evaluate_constraints(const Model& model, const VecX& q, ConstraintWorkspace& ws, VecX& phi, RowSparse* jac);

// The scalar coordinate of a tree joint with one (revolute angle, prismatic translation) at q, and
// its gradient with respect to the increments of body_p (g_p) and body_s (g_s).
double joint_coordinate(const Model& model, int joint, const VecX& q, double reference,
                        Eigen::Matrix<double, 1, 6>* g_p = nullptr, Eigen::Matrix<double, 1, 6>* g_s = nullptr);

}  // namespace loopsim
