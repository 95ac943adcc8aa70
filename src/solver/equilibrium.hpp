// Static equilibrium on the constraint manifold (the vehicle's design position settled under
// gravity, springs and tyre loads before t = 0): find q and multipliers λ, μ with
//
//   g(q, λ, μ) = Q(q, v = 0) − Φ_qᵀ λ − H_qᵀ μ = 0,    Φ(q) = 0,    H(q) = 0,
//
// where Q holds only the position-dependent forces (the effects at rest: no damping, no slip
// forces, no controller) and H fixes the coordinates along which the equilibrium is neutral (a
// vehicle's x, y and yaw on a flat road). Newton's method on the whole system, with the
// tangent ∂g/∂q (stiffness plus the geometric term −∂(Φ_qᵀλ)/∂q) by central differences of g in
// the increments (δr, δθ) and a backtracking line search on ‖(g, Φ, H)‖. Dense: the systems here
// have a few hundred unknowns.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "dynamics/effects.hpp"
#include "model/model.hpp"

namespace loopsim {

// One held scalar of the equilibrium: its value and gradient (1 × 6·nb, in increments) at q.
struct HeldScalar {
  std::string name;
  std::function<double(const VecX& q, Eigen::Matrix<double, 1, Eigen::Dynamic>* gradient)> value;
  double target = 0.0;
};

struct EquilibriumOptions {
  double force_tolerance = 1e-6;      // N and N·m: max |g_i| at the solution
  double constraint_tolerance = 1e-10;  // max |Φ_i|
  int max_iterations = 50;
  std::vector<char> active_rows;      // Φ rows enforced (empty: all); redundant rows switched off
  std::vector<DriverMotion> drivers;  // the drivers' motion (positions) during the solve
  // Generalized forces added to the effects' at q (6·nb, the bodies' convention: force in the
  // world frame, moment about the body origin in the body frame), e.g. a rig's applied loads.
  std::function<void(const VecX& q, VecX& Q)> applied;
};

struct EquilibriumResult {
  bool converged = false;
  int iterations = 0;
  double force_residual = 0.0, constraint_residual = 0.0;
  int worst_coordinate = -1;          // index in 6·nb of the largest |g_i|
  // μ of each held scalar at the returned q: the hold exerts the generalized force −μ·(its
  // gradient), e.g. −μ N along z at a point whose height is held (a rig's pad force).
  VecX held_multipliers;
};

// K d = rhs for a dense square K, as the equilibrium's Newton step K = [G −Aᵀ; A 0] needs: partial
// pivoting where its backward error is that of a stable elimination, else full pivoting (where
// partial pivoting's growth is large, as on Wilkinson's matrix).
VecX solve_dense_checked(const MatX& K, const VecX& rhs);

// Solves from q (on or near the manifold) in place. `effects` should hold the effects at rest
// (static_effects()).
EquilibriumResult solve_equilibrium(const Model& model, const Effects& effects, VecX& q, const std::vector<HeldScalar>& held,
                                    const EquilibriumOptions& options);

// The effects with everything that needs motion or time switched off (ForceElement::make_static):
// dampers, joint damping, speed control, aero and loads (the tyres keep their vertical springs; at
// rest they have no slip).
Effects static_effects(const Effects& effects);

}  // namespace loopsim
