// Projection onto the constraint manifold: the paper's Eqs. 17/17-a (positions) and 21/21-a
// (velocities), with the Lagrange-Newton iteration of Eq. 9 on
//
//   minimize ½ (x − x⁰)ᵀ M (x − x⁰)  subject to Φ(x) = 0                         (Eq. 15)
//
// Modified local parametrization (mlp, Eq. 17): at each iterate x⁽ᵏ⁾ solve
//   [M Φ_qᵀ; Φ_q 0]⁽ᵏ⁾ [δx; λ⁽ᵏ⁺¹⁾] = −[M (x⁽ᵏ⁾ − x⁰); Φ⁽ᵏ⁾],   x⁽ᵏ⁺¹⁾ = x⁽ᵏ⁾ ⊞ δx,
// i.e. the multipliers are not carried from one iterate to the next. The earlier local
// parametrization (lp, Eq. 17-a) carries them: the right-hand side has M(x⁽ᵏ⁾ − x⁰) + Φ_qᵀλ⁽ᵏ⁾
// and the solve gives δλ, λ⁽ᵏ⁺¹⁾ = λ⁽ᵏ⁾ + δλ. Both converge quadratically (the paper's theorem);
// mlp saves the (ncn + 1)·ngc operations of Φ_qᵀλ and the ncn of the update per iteration
// (Table 2). x − x⁰ is taken in the increment coordinates (δr, δθ) of README "Conventions":
// r − r⁰ and log(p⁰⁻¹ ⊗ p).
//
// The iteration stops when the violation π = Σ|Φ_i| (Eq. 18) is below the tolerance, or fails
// after max_iterations, or when π has stopped decreasing for three iterations (stagnated: then the
// tolerance asks for more than double precision gives on this model — π is a sum over ncn rows and
// its floor grows with ncn and with the condition of Φ_q M⁻¹ Φ_qᵀ). Velocities (Eqs. 21, 21-a) are the same problem with Φ̇ = Φ_q ẋ, linear in
// ẋ: one iteration solves it up to rounding and a second confirms π (Eq. 22) ≤ tolerance.
#pragma once

#include <vector>

#include "dynamics/constraints.hpp"
#include "model/model.hpp"
#include "solver/kkt.hpp"

namespace loopsim {

enum class ProjectionMethod { Mlp, Lp };

struct ProjectionOptions {
  ProjectionMethod method = ProjectionMethod::Mlp;
  double tolerance = 1e-10;    // on π
  int max_iterations = 25;
  bool record_history = false; // π before each iteration and at the end
};

struct ProjectionResult {
  bool converged = false;
  int iterations = 0;          // linear solves
  double violation = 0.0;      // π at the end
  int worst_row = -1;
  bool stagnated = false;      // π stopped decreasing above the tolerance: the tolerance is below
                               // what rounding allows for this model (ill-conditioned Φ_q M⁻¹ Φ_qᵀ)
  std::vector<double> history;
};

// Scratch shared by the projections and the dynamics: Φ, Φ_q and the factorization.
struct ProjectionWorkspace {
  ConstraintWorkspace constraints;
  RowSparse J;
  VecX phi;
  explicit ProjectionWorkspace(const Model& model)
      : constraints(model), J(make_constraint_jacobian(model)) {}
};

// Increment (6·nb) taking q0 to q: (r − r0, log(p0⁻¹ p)) per body.
VecX position_difference(const VecX& q, const VecX& q0);

// Projects q (from the integrator, x⁰) onto Φ(q, t) = 0 (t: the drivers' motion in ws.constraints); each iteration evaluates and factorizes
// Φ_q at the current iterate (full Newton: quadratic convergence).
ProjectionResult project_positions(const Model& model, VecX& q, KktSolver& kkt, ProjectionWorkspace& ws,
                                   const ProjectionOptions& options);

// Projects v onto Φ_q v = ν at q (ν = −Φ_t from the drivers' motion in ws.constraints); factorizes Φ_q(q) into kkt (reusable for Eq. 23 at q).
ProjectionResult project_velocities(const Model& model, const VecX& q, VecX& v, KktSolver& kkt,
                                    ProjectionWorkspace& ws, const ProjectionOptions& options);

}  // namespace loopsim
