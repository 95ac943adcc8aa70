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
// Stopping test (both iterations). At least one iteration is always made: near a singular pose a
// residual below the tolerance does not mean a state near the manifold — the distance along a
// nearly dependent direction is the residual divided by its singular value, and at a horizontal
// pass of the four-bar chain a velocity with π = 10⁻¹⁰ can carry a deformation velocity of 10⁻²
// that the index-1 equations then keep. After that, the iteration has converged when
//     π ≤ tolerance + π_floor,
// π_floor = Σ_r (rounding bound of row r as evaluated at the current iterate): what double
// precision can resolve for this Φ_q and state (evaluate_constraint_rounding for positions,
// γ_k (Σ_k |Φ_q,rk||v_k| + |ν_r|) for velocities; numerics.hpp). π is a sum over the rows, and so
// is its floor: a 2001-body chain spanning a kilometre cannot meet 10⁻¹⁰ in metres summed over 15 005
// rows, and it is not asked to (ProjectionResult::at_floor says when the floor decided).
// When π stops decreasing (three iterations without halving) above that:
//  * positions (Eq. 17, factored Exact: every row enforced) fail: no nearby pose meets the
//    constraints (a driver pulling the mechanism past its reach, a step too large);
//  * velocities (Eq. 21, factored Release, the factorization Eq. 23 reuses) have met every row the
//    solve resolves: the problem is linear, so what remains lies in directions released as
//    numerically dependent (σ < √u, numerics.hpp) at a singular pose. That is accepted and reported
//    (ProjectionResult::released, and per run the singular passages with their worst π), never
//    hidden: enforcing those directions would project onto a tangent space that double precision
//    cannot resolve there (its tilt is u/σ: 10⁻⁴ at σ = 10⁻¹²), which measurably throws the four-bar
//    chain off its branch.
// The tilt sets the accuracy floor at singular passes: a step landing where the relative eigenvalue
// is σ ≈ 10⁻⁷ (about 10⁻⁴ s from a horizontal pass of the four-bar at rk4 h = 10⁻⁴) gets a velocity
// off by V u/σ ≈ 5·10⁻⁹ m/s, 2–4·10⁻⁸ J in energy, whichever way it is projected (releasing those
// directions in the velocity projection too was measured 8× worse: the integrator's own velocity
// there carries the released accelerations). So the error against a closed form falls with the
// step or tolerance down to about 10⁻⁸–10⁻⁶ per ten passes, and no further (README, hard cases).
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
  bool stagnated = false;      // π stopped decreasing above tolerance + floor
  bool released = false;       // velocities: stagnated with the rest in released directions (accepted)
  bool at_floor = false;       // converged with π above the tolerance but within its rounding floor
  double floor = 0.0;          // π_floor at the last test (0 when the tolerance was met without it)
  std::vector<double> history;
};

// Scratch shared by the projections and the dynamics: Φ, Φ_q and the factorization.
struct ProjectionWorkspace {
  ConstraintWorkspace constraints;
  RowSparse J;
  VecX phi;
  double length;  // characteristic_length(model)
  explicit ProjectionWorkspace(const Model& model);
};

// Increment (6·nb) taking q0 to q: (r − r0, log(p0⁻¹ p)) per body.
VecX position_difference(const VecX& q, const VecX& q0);

// Projects q (from the integrator, x⁰) onto Φ(q, t) = 0 (t: the drivers' motion in ws.constraints);
// each iteration evaluates and factorizes Φ_q at the current iterate (full Newton: quadratic
// convergence), with every row enforced (Regularization::Exact).
// factorized: kkt already holds ws.J factorized (Release) at a pose within rounding of q — the
// integrator's last stage, before its quaternions were normalized (a factorization of another
// matrix object is not reused: the refinement must run against ws.J). The first iteration then
// solves with it: the Newton step is the same to rounding (the refinement runs against Φ_q at q,
// and Release differs from Exact only in directions a Release solve reports as released), and one
// factorization per step is saved. A released solve, or a second iteration, factorizes Exact.
ProjectionResult project_positions(const Model& model, VecX& q, KktSolver& kkt, ProjectionWorkspace& ws,
                                   const ProjectionOptions& options, bool factorized = false);

// Projects v onto Φ_q v = ν at q (ν = −Φ_t from the drivers' motion in ws.constraints); factorizes
// Φ_q(q) into kkt with Regularization::Release (reusable for Eq. 23 at q).
ProjectionResult project_velocities(const Model& model, const VecX& q, VecX& v, KktSolver& kkt,
                                    ProjectionWorkspace& ws, const ProjectionOptions& options);

}  // namespace loopsim
