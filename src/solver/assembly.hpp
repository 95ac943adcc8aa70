// Assembly: bring positions onto the constraint manifold Φ(q) = 0 from a guess that may be far
// from it or at a singular pose (DESIGN.md §4: assemble is not project).
//
// Two damped Gauss-Newton (Levenberg-Marquardt) phases on ½‖r‖², each with the minimum-W-norm step
//     δx = −W⁻¹ Jᵀ (J W⁻¹ Jᵀ + μ I)⁻¹ r
// factored sparse (LDLᵀ, AMD order), so that a 2001-body chain assembles in milliseconds per
// iteration and memory follows the rows' coupling. μ adapts (Nielsen): it shrinks after a good
// step and grows after a bad one. A stall (a saddle of ‖r‖², e.g. a straight chain that must fold
// to close) is left by a small deterministic perturbation and a restart.
//  1. Joint space: the tree's revolute, continuous and prismatic coordinates θ (those not held),
//     poses by forward kinematics from them, and only the rows the tree does not satisfy by
//     construction as residuals (loops, couplings, drivers, held loop coordinates); W weighs a
//     revolute coordinate like an arc of the characteristic length L. This is how a tree-based
//     simulator assembles, and it converges where moving every body freely wanders: a leg whose
//     two long rods must swing into place closes in a few steps. The tree joints stay exact, so a
//     failure names the loop that stays open.
//  2. Cartesian coordinates, every row (what Eqs. 17/21/23 see), W = diag(I₃, L²·I₃) per body:
//     from the joint-space solution it only polishes the last digits; when phase 1 did not close the
//     loops (a loop to the ground across a floating base, which θ does not move), it starts again
//     from the given pose.
#pragma once

#include <string>
#include <vector>

#include "dynamics/constraints.hpp"
#include "model/model.hpp"

namespace loopsim {

struct AssemblyOptions {
  double tolerance = 1e-12;   // on max_i |Φ_i| (m or rad); far below any modelling accuracy
  int max_iterations = 500;
  int max_restarts = 8;
  std::vector<DriverMotion> drivers;  // the drivers' motion at the assembly time (empty: held at zero)
};

struct AssemblyResult {
  bool converged = false;
  int iterations = 0;
  int restarts = 0;
  double residual = 0.0;      // max_i |Φ_i| at the returned q
  int worst_row = -1;         // row of the largest |Φ_i|
};

// A joint coordinate held at a value during assembly (scene `hold`), or a joint rate.
struct CoordinateTarget {
  int joint = -1;   // index in Model::joints (a joint with a scalar coordinate)
  double value = 0.0;
};

// Characteristic length of the model (m): the largest joint-frame offset from a body COM.
double characteristic_length(const Model& model);

// Rows of the residual beyond ncn are the held coordinates, in order (worst_row may point there).
AssemblyResult assemble_positions(const Model& model, VecX& q, const AssemblyOptions& options = {},
                                  const std::vector<CoordinateTarget>& hold = {});

// Consistent velocities: the v of least kinetic energy ½ vᵀ M v with Φ_q v = ν and the given
// joint rates (the Schur complement A M⁻¹ Aᵀ of those rows, sparse, regularized and refined, so
// redundant rows are harmless). Returns max |residual| of those rows (non-zero when the given rates
// contradict the constraints).
// Driver rows take their rate ḟ from `drivers` (empty: zero).
double assemble_velocities(const Model& model, const VecX& q, const std::vector<CoordinateTarget>& rates, VecX& v,
                           const std::vector<DriverMotion>& drivers = {});

}  // namespace loopsim
