// Integrators see a narrow interface (DESIGN.md §4): a first-order system ẏ = f(t, y) with
// y = (q, v) stacked, and nothing of multibody dynamics. The simulation driver projects y onto the
// constraint manifold after every accepted step and tells the integrator (accepted()), so that
// multistep methods can refresh their history at the projected point.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "common/math.hpp"
#include "model/solver_settings.hpp"

namespace loopsim {

struct OdeSystem {
  int n = 0;                                                          // size of y
  std::function<void(double t, const VecX& y, VecX& ydot)> rhs;       // ẏ = f(t, y); may throw
};

struct IntegratorOptions {
  double rtol = 1e-8;     // error control: err_i / (atol + rtol·max(|y_i|, |y_new_i|)), RMS over i ≤ 1
  double atol = 1e-8;
  double h0 = 1e-3;       // fixed step (rk4, implicit) or first trial step (dopri5, abm)
  double h_min = 1e-12;   // adaptive methods fail below this
  double h_max = 1e300;
};

struct IntegratorStats {
  long steps = 0;         // accepted
  long rejected = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;   // implicit: finite-difference Jacobians of f
  long newton_iterations = 0;      // implicit
};

// Thrown when a step cannot be taken (step size underflow, Newton failure, non-finite values).
struct IntegrationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string name() const = 0;
  // Advances (t, y) by one accepted step of at most h_limit (> 0); adaptive methods retry
  // internally after rejections and propose their next step themselves. Returns the step taken.
  // Requires accepted() to have been called at (t, y) first.
  virtual double step(const OdeSystem& sys, double& t, VecX& y, double h_limit) = 0;
  // Called once before the first step, and after every accepted step once the driver has
  // projected y (y may differ from what step() produced). Evaluates f(t, y) as needed.
  virtual void accepted(const OdeSystem& sys, double t, const VecX& y) = 0;
  // Like accepted(), at a point where f or the state jumps (a knot of an input table): methods
  // with a history start afresh there instead of interpolating across the discontinuity.
  virtual void restart(const OdeSystem& sys, double t, const VecX& y) { accepted(sys, t, y); }
  // f(t, y) at the last accepted point (for dense output).
  virtual const VecX& derivative() const = 0;
  const IntegratorStats& stats() const { return stats_; }

 protected:
  IntegratorStats stats_;
};

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind, const IntegratorOptions& options);
// By name (rk4 | dopri5 | abm | implicit): throws std::invalid_argument for another.
std::unique_ptr<Integrator> make_integrator(const std::string& name, const IntegratorOptions& options);

}  // namespace loopsim
