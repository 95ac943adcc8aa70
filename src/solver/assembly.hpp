// Assembly: bring positions onto the constraint manifold Φ(q) = 0 from a guess that may be far
// from it or at a singular pose (DESIGN.md §4: assemble is not project).
//
// Damped Gauss-Newton (Levenberg-Marquardt) on ½‖Φ‖², in the metric W = diag(I₃, L²·I₃) per
// body (L: the model's characteristic length, so that rotations and translations weigh alike):
//     δq = −W⁻¹ Φ_qᵀ (Φ_q W⁻¹ Φ_qᵀ + μ I)⁻¹ Φ,
// the minimum-W-norm correction for μ → 0 (so redundant rows cost nothing and the pose moves as
// little as it must). μ adapts (Nielsen): it shrinks after a good step and grows after a bad one.
// A stall (a saddle of ‖Φ‖², e.g. a straight chain that must fold to close) is left by a small
// deterministic perturbation and a restart.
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

// Consistent velocities: the v closest to zero in the (diagonal) kinetic-energy norm with Φ_q v = 0 and the
// given joint rates (minimum-norm least squares through a complete orthogonal decomposition, so
// redundant rows are harmless). Returns max |residual| of those rows (non-zero when the given rates
// contradict the constraints).
// Driver rows take their rate ḟ from `drivers` (empty: zero).
double assemble_velocities(const Model& model, const VecX& q, const std::vector<CoordinateTarget>& rates, VecX& v,
                           const std::vector<DriverMotion>& drivers = {});

}  // namespace loopsim
