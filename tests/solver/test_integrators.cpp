// The integrators of make_integrator: convergence orders, error control, stiffness, the
// accepted() protocol (the driver projects y between steps), failure modes and determinism.
// Every tolerance below says where it comes from; none was widened to make a test pass.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "solver/integrator.hpp"

namespace loopsim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;
const std::vector<std::string> kAllMethods = {"rk4", "dopri5", "abm", "implicit"};

// A problem with its closed-form solution.
struct Problem {
  std::string name;
  OdeSystem sys;
  double T;
  std::function<VecX(double)> exact;
};

// The harmonic oscillator y' = (y2, −y1) over ten periods: y = (cos t, −sin t). Errors accumulate
// linearly over the ~10³ steps.
Problem harmonic() {
  Problem p{"harmonic", {}, 20 * kPi, [](double t) { return (VecX(2) << std::cos(t), -std::sin(t)).finished(); }};
  p.sys.n = 2;
  p.sys.rhs = [](double, const VecX& y, VecX& f) { f << y[1], -y[0]; };
  return p;
}

// A nonlinear, non-autonomous one (so that the order conditions beyond linear problems matter):
// y' = −2t y², y = 1/(1 + t²), over [0, 10].
Problem riccati() {
  Problem p{"riccati", {}, 10.0, [](double t) { return (VecX(1) << 1 / (1 + t * t)).finished(); }};
  p.sys.n = 1;
  p.sys.rhs = [](double t, const VecX& y, VecX& f) { f[0] = -2 * t * y[0] * y[0]; };
  return p;
}

// Prothero–Robinson, y' = −λ (y − sin t) + cos t with λ = 1e6: the solution through y(0) = 0 is
// sin t, and every other solution collapses onto it at rate 1e6.
OdeSystem prothero_robinson() {
  OdeSystem sys;
  sys.n = 1;
  sys.rhs = [](double t, const VecX& y, VecX& f) { f[0] = -1e6 * (y[0] - std::sin(t)) + std::cos(t); };
  return sys;
}

// A front: y' = K (1 − y²) has the solution tanh(K (t − 1)), quiet, then a jump from −1 to 1 over
// ~1/K around t = 1. Started at t0 = 1 − 6/K so that y(t0) = tanh(−6) is well resolved.
constexpr double kFrontK = 100.0;
constexpr double kFrontT0 = 1 - 6 / kFrontK;
OdeSystem front() {
  OdeSystem sys;
  sys.n = 1;
  sys.rhs = [](double, const VecX& y, VecX& f) { f[0] = kFrontK * (1 - y[0] * y[0]); };
  return sys;
}

IntegratorOptions tolerances(double tol, double h0 = 1e-3) {
  IntegratorOptions o;
  o.rtol = o.atol = tol;
  o.h0 = h0;
  return o;
}

// Drives an integrator from (t0, y) to T like the simulation driver: accepted() at every point,
// steps of at most h_limit (a remainder within rounding of h_limit is taken whole rather than
// leaving a sliver), the last one landing on T. `after_step` may replace y (as the driver's
// projection does) before accepted() is called.
void integrate(Integrator& integrator, const OdeSystem& sys, double t0, VecX& y, double T,
               double h_limit = kInf, const std::function<void(double, VecX&)>& after_step = nullptr) {
  double t = t0;
  integrator.accepted(sys, t, y);
  while (t < T * (1 - 1e-12)) {
    const double remaining = T - t;
    const double h = integrator.step(sys, t, y, remaining <= h_limit * (1 + 1e-9) ? remaining : h_limit);
    if (h == remaining || T - t < 1e-12 * T) t = T;
    if (after_step) after_step(t, y);
    integrator.accepted(sys, t, y);
  }
}

// Least-squares slope of log(error) against log(x).
double fitted_slope(const std::vector<double>& x, const std::vector<double>& err) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double u = std::log(x[i]), v = std::log(err[i]);
    sx += u, sy += v, sxx += u * u, sxy += u * v;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// Global error at T of `method` with steps bounded by T/N, for each N; returns the fitted order.
// For abm, `options` makes the steps effectively fixed (see Order.FixedStepMethodsConvergeAtTheirOrder).
double measured_order(const Problem& p, const std::string& method, const IntegratorOptions& options,
                      const std::vector<int>& Ns) {
  std::vector<double> h, err;
  for (int N : Ns) {
    IntegratorOptions o = options;
    if (method != "abm") o.h0 = p.T / N;
    auto integrator = make_integrator(method, o);
    VecX y = p.exact(0);
    integrate(*integrator, p.sys, 0, y, p.T, p.T / N);
    if (method == "abm") {
      EXPECT_EQ(integrator->stats().rejected, 0);  // so its steps were the T/N asked for
    } else {
      EXPECT_EQ(integrator->stats().steps, N) << method;
    }
    h.push_back(p.T / N);
    err.push_back((y - p.exact(p.T)).norm());
  }
  const double order = fitted_slope(h, err);
  std::printf("%-8s on %-8s errors %.2e … %.2e, order %.3f\n", method.c_str(), p.name.c_str(), err.front(),
              err.back(), order);
  return order;
}

// ---------------------------------------------------------------------------------------------

TEST(Factory, MakesTheFourMethodsAndRejectsUnknownNames) {
  for (const std::string& name : kAllMethods) EXPECT_EQ(make_integrator(name, {})->name(), name);
  EXPECT_THROW(make_integrator("nope", {}), std::invalid_argument);
  IntegratorOptions bad;
  bad.h0 = 0;
  EXPECT_THROW(make_integrator("rk4", bad), std::invalid_argument);
}

TEST(Protocol, StepRequiresAcceptedAtTheCurrentPoint) {
  const Problem p = harmonic();
  for (const std::string& name : kAllMethods) {
    auto integrator = make_integrator(name, {});
    double t = 0;
    VecX y = p.exact(0);
    EXPECT_THROW(integrator->step(p.sys, t, y, 0.1), std::logic_error) << name;
    integrator->accepted(p.sys, t, y);
    integrator->step(p.sys, t, y, 0.1);
    EXPECT_THROW(integrator->step(p.sys, t, y, 0.1), std::logic_error) << name;  // accepted() not called again
  }
}

// A driver's h_limit below h_min (the sliver left before an output time) is a step like any other.
TEST(Protocol, ASliverBelowHMinIsHonoured) {
  const Problem p = harmonic();
  for (const std::string& name : kAllMethods) {
    auto integrator = make_integrator(name, {});
    double t = 1.0;
    VecX y = p.exact(t);
    integrator->accepted(p.sys, t, y);
    EXPECT_EQ(integrator->step(p.sys, t, y, 1e-14), 1e-14) << name;
    EXPECT_EQ(t, 1.0 + 1e-14) << name;
  }
}

// Orders from the global error at T over three halvings of h, on both problems. The step ranges
// keep every error in the asymptotic range (each halving's log2 ratio is within 0.15 of p) and
// far above rounding and Newton noise, so the fitted slope must lie within ±0.2 of the order (3.8–4.2
// for order 4). implicit runs with rtol = atol = 1e-12, since its Newton tolerance
// scales with them: at the default 1e-8 the iteration error visibly shifts the smallest riccati
// error (N = 800: 4.4e-10 instead of 2.5e-10).
// abm is adaptive; its steps are made effectively fixed: h_limit = T/N bounds them, a loose
// tolerance (1e-3, far above its local error estimates there) never rejects (checked), and a tiny
// first step (1e-6) makes the start-up at orders 1–3 negligible while the step doubles up to T/N.
TEST(Order, FixedStepMethodsConvergeAtTheirOrder) {
  IntegratorOptions tight = tolerances(1e-12), loose = tolerances(1e-3, 1e-6);
  for (const Problem& p : {harmonic(), riccati()}) {
    const std::vector<int> Ns = p.name == "harmonic" ? std::vector<int>{1000, 2000, 4000, 8000}
                                                     : std::vector<int>{100, 200, 400, 800};
    EXPECT_NEAR(measured_order(p, "rk4", {}, Ns), 4.0, 0.2) << p.name;
    EXPECT_NEAR(measured_order(p, "implicit", tight, Ns), 3.0, 0.2) << p.name;
    EXPECT_NEAR(measured_order(p, "abm", loose, Ns), 4.0, 0.2) << p.name;
  }
}

// Tolerance proportionality of the adaptive methods over five decades, on the riccati problem
// (decaying, so the error does not pile up over the run). Theory for a per-step error control:
// dopri5 propagates the fifth-order solution while controlling the fourth-order estimate, so the
// global error ∝ tol; abm controls the error of the solution it propagates (order 4), so the
// global error ∝ tol^(4/5). The fitted exponent must be within ±0.2 of that (the step sequences
// of runs of 20–500 steps change in discrete jumps, which scatters single points), and every error
// within 100× of the tolerance.
TEST(Tolerance, AdaptiveErrorsFollowTheTolerance) {
  const Problem p = riccati();
  for (const auto& [method, exponent] : {std::pair<std::string, double>{"dopri5", 1.0}, {"abm", 0.8}}) {
    std::vector<double> tol, err;
    for (double tl : {1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10}) {
      auto integrator = make_integrator(method, tolerances(tl));
      VecX y = p.exact(0);
      integrate(*integrator, p.sys, 0, y, p.T);
      tol.push_back(tl);
      err.push_back((y - p.exact(p.T)).norm());
      EXPECT_LT(err.back(), 100 * tl) << method << " tol " << tl;
      std::printf("%-6s tol %.0e: error %.2e (%5.2f tol), %4ld steps, %2ld rejected, %5ld f\n", method.c_str(), tl,
                  err.back(), err.back() / tl, integrator->stats().steps, integrator->stats().rejected,
                  integrator->stats().rhs_evaluations);
    }
    const double slope = fitted_slope(tol, err);
    EXPECT_NEAR(slope, exponent, 0.2) << method;
    std::printf("%-6s error ∝ tol^%.3f\n", method.c_str(), slope);
  }
}

// Accuracy check: 1e-9 relative with rtol = atol = 1e-11, on ten periods of the
// oscillator (where the error accumulates over ~2300 steps).
TEST(Dopri5, ReproducesTheOscillatorTo1e9) {
  const Problem p = harmonic();
  auto integrator = make_integrator("dopri5", tolerances(1e-11));
  VecX y = p.exact(0);
  integrate(*integrator, p.sys, 0, y, p.T);
  const VecX exact = p.exact(p.T);
  const double relative = (y - exact).norm() / exact.norm();
  EXPECT_LT(relative, 1e-9);
  std::printf("dopri5 tol 1e-11: relative error %.2e in %ld steps\n", relative, integrator->stats().steps);
}

// The front ends a quiet phase in which the proposals grow; steps into the front fail the error
// test. Ahead of the front the problem is unstable (∂f/∂y = 2K = 200), which amplifies the local
// errors there; behind it they decay at the same rate, so at T = 2 the solution is back to the
// tolerance: 1e-6 is 100× the 1e-8 tolerance.
TEST(Rejection, HappensAndIsCountedOnAFastTransient) {
  for (const std::string method : {"dopri5", "abm"}) {
    auto integrator = make_integrator(method, tolerances(1e-8));
    const OdeSystem sys = front();
    const double T = 2;
    VecX y(1);
    y << std::tanh(kFrontK * (kFrontT0 - 1));
    integrate(*integrator, sys, kFrontT0, y, T);
    const IntegratorStats& s = integrator->stats();
    EXPECT_GT(s.rejected, 0) << method;
    EXPECT_NEAR(y[0], std::tanh(kFrontK * (T - 1)), 1e-6) << method;
    std::printf("%-6s on the front: %ld steps, %ld rejected\n", method.c_str(), s.steps, s.rejected);
  }
}

// Stiff: Prothero–Robinson with h = 0.01 has hλ = 1e4. The L-stable SDIRK damps everything off
// the solution and follows sin t; its error is about (local error of the smooth part)/(hλ), far
// below the required 1e-4. RK4's amplification factor at z = −1e4 is ≈ z⁴/24 ≈ 4e14 per step, so
// within the 100 steps |y| exceeds 1e100 or overflows (IntegrationError for non-finite values).
TEST(Stiff, ImplicitIsStableWhereRk4BlowsUp) {
  const OdeSystem sys = prothero_robinson();
  IntegratorOptions o;
  o.h0 = 0.01;
  {
    auto integrator = make_integrator("implicit", o);
    VecX y = VecX::Zero(1);
    double max_error = 0;
    integrate(*integrator, sys, 0, y, 1.0, kInf,
              [&](double t, VecX& yy) { max_error = std::max(max_error, std::abs(yy[0] - std::sin(t))); });
    EXPECT_EQ(integrator->stats().steps, 100);
    EXPECT_LT(max_error, 1e-4);
    // The problem is linear: one Jacobian serves the whole run, and with it (exact up to the
    // difference quotient's 1e-8) Newton's first update solves each stage; the second confirms.
    EXPECT_EQ(integrator->stats().jacobian_evaluations, 1);
    EXPECT_LE(integrator->stats().newton_iterations, 2 * 3 * 100);
    std::printf("implicit on Prothero–Robinson: max error %.2e, %ld Jacobians, %ld Newton iterations\n", max_error,
                integrator->stats().jacobian_evaluations, integrator->stats().newton_iterations);
  }
  {
    auto integrator = make_integrator("rk4", o);
    VecX y = VecX::Zero(1);
    bool blew_up = false;
    try {
      integrate(*integrator, sys, 0, y, 1.0);
      blew_up = !(std::abs(y[0]) < 1e100);
    } catch (const IntegrationError&) {
      blew_up = true;
    }
    EXPECT_TRUE(blew_up);
  }
}

// The accepted() hook, one-step methods: after a step the driver replaces y by a different value.
// The next step must start from it, i.e. be the step a fresh integrator takes from there. rk4 and
// dopri5 (whose proposals exceed the 1e-3 limit at tolerance 1e-6) compute bit for bit the same;
// implicit may reuse the previous point's Jacobian, so the two agree to Newton's tolerance,
// 1e-3 × (1e-8 + 1e-8|y|) ≈ 2e-11 per stage; 1e-9 leaves room for three stages.
TEST(Accepted, NextStepStartsFromTheReplacedValue) {
  const Problem p = harmonic();
  for (const std::string method : {"rk4", "dopri5", "implicit"}) {
    const IntegratorOptions o = tolerances(method == "dopri5" ? 1e-6 : 1e-8);
    auto integrator = make_integrator(method, o);
    double t = 0;
    VecX y = p.exact(0);
    integrator->accepted(p.sys, t, y);
    integrator->step(p.sys, t, y, 1e-3);
    y *= 1.1;  // a jump no projection would make: a stale y cannot go unnoticed
    integrator->accepted(p.sys, t, y);
    VecX f_expected(2);
    p.sys.rhs(t, y, f_expected);
    EXPECT_EQ(integrator->derivative(), f_expected) << method;
    const double t_start = t;
    const VecX y_start = y;
    integrator->step(p.sys, t, y, 1e-3);

    auto fresh = make_integrator(method, o);
    double t_ref = t_start;
    VecX y_ref = y_start;
    fresh->accepted(p.sys, t_ref, y_ref);
    fresh->step(p.sys, t_ref, y_ref, 1e-3);
    EXPECT_EQ(t, t_ref) << method;
    if (method == "implicit") {
      EXPECT_LT((y - y_ref).norm(), 1e-9) << method;
    } else {
      EXPECT_EQ(y, y_ref) << method;
    }
  }
}

// The accepted() hook, abm: at effectively fixed step (as in Order.FixedStepMethodsConvergeAtTheirOrder)
// the driver replaces y by the exact solution after every step. Each step then starts from exact
// data, with a history re-evaluated there, so its error is the local error C h⁵ of an order-4
// method: slope 5 ± 0.2 (as for the orders), and far below the global error of the free run,
// which accumulates ~N local errors (at least 100× for N ≥ 1000).
TEST(Accepted, AbmKeepsItsOrderWhenYIsReplacedByTheExactSolution) {
  const Problem p = harmonic();
  std::vector<double> h, local;
  for (int N : {1000, 2000, 4000, 8000}) {
    h.push_back(p.T / N);
    auto integrator = make_integrator("abm", tolerances(1e-3, 1e-6));
    VecX y = p.exact(0);
    double max_error = 0;
    integrate(*integrator, p.sys, 0, y, p.T, h.back(), [&](double t, VecX& yy) {
      max_error = std::max(max_error, (yy - p.exact(t)).norm());
      yy = p.exact(t);
    });
    local.push_back(max_error);

    auto free_run = make_integrator("abm", tolerances(1e-3, 1e-6));
    VecX y_free = p.exact(0);
    integrate(*free_run, p.sys, 0, y_free, p.T, h.back());
    EXPECT_LT(100 * max_error, (y_free - p.exact(p.T)).norm()) << N;
  }
  const double slope = fitted_slope(h, local);
  EXPECT_NEAR(slope, 5.0, 0.2);
  std::printf("abm with exact replacement: local errors %.2e … %.2e, slope %.3f\n", local.front(), local.back(), slope);
}

// The accepted() hook, abm after a jump: scaling y by 1.1 mid-run leaves a history of derivatives
// that no longer fits y except for the newest value, which accepted() re-evaluated. The error test
// notices, the step shrinks until the mismatch no longer matters, and the method follows the new
// solution, 1.1× the old one, for a period. Its error-per-step control
// accumulates up to ~(steps)·tol·(1 + |y|) ≈ 130 × 2.1e-8 ≈ 3e-6 at tol 1e-8; 1e-5 allows for the
// estimates being asymptotic. Starting from a stale y would leave an error of 0.1.
TEST(Accepted, AbmFollowsAJumpInY) {
  const Problem p = harmonic();
  const double t_jump = 1.0, T = t_jump + 2 * kPi;
  auto integrator = make_integrator("abm", tolerances(1e-8));
  VecX y = p.exact(0);
  integrate(*integrator, p.sys, 0, y, t_jump);
  y *= 1.1;
  integrate(*integrator, p.sys, t_jump, y, T);
  EXPECT_LT((y - 1.1 * p.exact(T)).norm(), 1e-5);
}

// A driver that stops at every output time (every 0.1 over ten periods, with t snapped to k·0.1,
// so the remainders before the outputs leave steps of any length down to slivers). The adaptive
// methods must neither lose accuracy nor restart: a clipped step is shorter, hence no less
// accurate, and does not lower the next proposal, so each of the 628 outputs costs at most one
// extra step. (abm keeps its history nodes apart by replacing the newest one after a sliver, and
// continues across the driver's rounding of t; a restart would cost a ramp-up from h0 each time.)
// The clipped error may differ from the free run's by the changed step sequence: at most 2×.
TEST(Accepted, OutputTimesDoNotDisturbTheAdaptiveMethods) {
  const Problem p = harmonic();
  const double every = 0.1;
  for (const std::string method : {"dopri5", "abm"}) {
    auto free_run = make_integrator(method, tolerances(1e-8));
    VecX y_free = p.exact(0);
    integrate(*free_run, p.sys, 0, y_free, p.T);
    const double free_error = (y_free - p.exact(p.T)).norm();

    auto clipped = make_integrator(method, tolerances(1e-8));
    VecX y = p.exact(0);
    double t = 0;
    long outputs = 0;
    clipped->accepted(p.sys, t, y);
    while (t < p.T * (1 - 1e-12)) {
      const double target = std::min(p.T, static_cast<double>(outputs + 1) * every);
      clipped->step(p.sys, t, y, target - t);
      if (std::abs(target - t) <= 1e-12 * p.T) {
        t = target;
        ++outputs;
      }
      clipped->accepted(p.sys, t, y);
    }
    const double error = (y - p.exact(p.T)).norm();
    EXPECT_LE(clipped->stats().steps, free_run->stats().steps + outputs) << method;
    EXPECT_LT(error, 2 * free_error) << method;
    std::printf("%-6s with outputs every %.1f: %ld steps (free run %ld), error %.2e (free run %.2e)\n", method.c_str(),
                every, clipped->stats().steps, free_run->stats().steps, error, free_error);
  }
}

// Slivers and projection noise together: every tenth step the driver asks for a 1e-9 step, and
// after every step it moves y by up to 1e-9 (as a projection onto a constraint manifold would).
// A one-step method pays one extra step per sliver and nothing else; abm must do the same: it
// keeps its history nodes apart (interpolating through nodes 1e-9 apart would amplify the noise
// in f by ~h/1e-9 and make the error test reject thousands of steps). So the steps are bounded by
// the free run's (with the same noise) plus the slivers, and the error by 2× the free run's.
TEST(Accepted, SliversAndProjectionNoiseDoNotDisturbTheAdaptiveMethods) {
  const Problem p = harmonic();
  for (const std::string method : {"dopri5", "abm"}) {
    auto run = [&](bool slivers, long& steps, long& extra) {
      IntegratorOptions o = tolerances(1e-8);
      o.h_min = 1e-14;
      auto integrator = make_integrator(method, o);
      std::uint64_t state = 12345;  // a fixed linear congruential sequence: deterministic noise
      auto noise = [&state] {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        return 1e-9 * (static_cast<double>(state >> 11) / 9007199254740992.0 * 2 - 1);
      };
      VecX y = p.exact(0);
      double t = 0;
      extra = 0;
      integrator->accepted(p.sys, t, y);
      for (long n = 1; t < p.T * (1 - 1e-12); ++n) {
        const bool sliver = slivers && n % 10 == 0;
        extra += sliver;
        integrator->step(p.sys, t, y, sliver ? 1e-9 : p.T - t);
        if (p.T - t < 1e-12 * p.T) t = p.T;
        y[0] += noise();
        y[1] += noise();
        integrator->accepted(p.sys, t, y);
      }
      steps = integrator->stats().steps;
      return (y - p.exact(p.T)).norm();
    };
    long free_steps, sliver_steps, slivers;
    const double free_error = run(false, free_steps, slivers);
    const double error = run(true, sliver_steps, slivers);
    EXPECT_LE(sliver_steps, free_steps + slivers) << method;
    EXPECT_LT(error, 2 * free_error) << method;
    std::printf("%-6s with %ld slivers and noise: %ld steps (free run %ld), error %.2e (free run %.2e)\n",
                method.c_str(), slivers, sliver_steps, free_steps, error, free_error);
  }
}

// abm's formulas, checked by hand: after six steps of exactly h (the start-up doubles up to the
// h_limit), the history is uniform and the step is the classic pair, AB4 predictor
// (55, −59, 37, −9)/24 and AM4 corrector (9, 19, −5, 1)/24 (HNW I, §III.1). Before that step the
// driver scales y by 1 + 1e-3, so the newest history value must be f at the new y, as accepted()
// re-evaluates it (the final E of PECE); a stale f_n would shift the result by ~h·1e-3 = 1e-5.
// The weights are computed from the actual node times, uniform up to rounding (~1e-17 s), so the
// step agrees with the hand-computed one to rounding: 1e-13.
TEST(Abm, UniformStepsAreTheClassicPecePairFromTheReplacedValue) {
  const Problem p = harmonic();
  const double h = 0.01;
  auto integrator = make_integrator("abm", tolerances(1e-3, 1e-6));
  double t = 0;
  VecX y = p.exact(0);
  std::vector<VecX> accepted_y{y};
  integrator->accepted(p.sys, t, y);
  for (int uniform = 0; uniform < 6;) {
    uniform = integrator->step(p.sys, t, y, h) == h ? uniform + 1 : 0;
    integrator->accepted(p.sys, t, y);
    accepted_y.push_back(y);
  }
  y *= 1 + 1e-3;
  integrator->accepted(p.sys, t, y);
  auto f = [&](const VecX& x) {
    VecX fx(2);
    p.sys.rhs(0, x, fx);
    return fx;
  };
  const std::size_t n = accepted_y.size() - 1;
  const VecX f0 = f(y), f1 = f(accepted_y[n - 1]), f2 = f(accepted_y[n - 2]), f3 = f(accepted_y[n - 3]);
  const VecX y_pred = y + h / 24 * (55 * f0 - 59 * f1 + 37 * f2 - 9 * f3);
  const VecX expected = y + h / 24 * (9 * f(y_pred) + 19 * f0 - 5 * f1 + f2);
  EXPECT_EQ(integrator->step(p.sys, t, y, h), h);
  EXPECT_LT((y - expected).norm(), 1e-13);
}

// accepted() at the end of the last step continues the history, also when the driver rounded t
// (snapping to an output time moves it by an ulp or so); at any other time it restarts abm at
// order 1 with the first trial step h0.
TEST(Abm, AcceptedElsewhereRestartsButRoundingOfTDoesNot) {
  const Problem p = harmonic();
  const IntegratorOptions o = tolerances(1e-8);
  for (const bool elsewhere : {false, true}) {
    auto integrator = make_integrator("abm", o);
    double t = 0;
    VecX y = p.exact(0);
    integrator->accepted(p.sys, t, y);
    for (int i = 0; i < 50; ++i) {
      integrator->step(p.sys, t, y, kInf);
      integrator->accepted(p.sys, t, y);
    }
    const double h_before = integrator->step(p.sys, t, y, kInf);
    ASSERT_GT(h_before, 10 * o.h0);
    t = elsewhere ? t + 0.5 : std::nextafter(std::nextafter(t, kInf), kInf);
    y = p.exact(t);
    integrator->accepted(p.sys, t, y);
    const double h_after = integrator->step(p.sys, t, y, kInf);
    if (elsewhere) {
      EXPECT_LE(h_after, o.h0);
    } else {
      EXPECT_GT(h_after, 0.5 * h_before);
    }
  }
}

// Two runs of every method on the same problem are bit for bit the same, statistics included.
TEST(Determinism, TwoRunsAreIdentical) {
  const OdeSystem sys = front();
  for (const std::string& method : kAllMethods) {
    auto once = [&] {
      auto integrator = make_integrator(method, tolerances(1e-8, 1e-3));
      VecX y(1);
      y << std::tanh(kFrontK * (kFrontT0 - 1));
      integrate(*integrator, sys, kFrontT0, y, 1.5);
      return std::make_pair(y, integrator->stats());
    };
    const auto [y1, s1] = once();
    const auto [y2, s2] = once();
    EXPECT_EQ(y1, y2) << method;
    EXPECT_EQ(s1.steps, s2.steps) << method;
    EXPECT_EQ(s1.rejected, s2.rejected) << method;
    EXPECT_EQ(s1.rhs_evaluations, s2.rhs_evaluations) << method;
    EXPECT_EQ(s1.newton_iterations, s2.newton_iterations) << method;
  }
}

// stats_ counts every call of f, including the Jacobian columns of the implicit method.
TEST(Stats, CountEveryRightHandSideCall) {
  for (const std::string& method : kAllMethods) {
    long calls = 0;
    OdeSystem sys = harmonic().sys;
    const auto inner = sys.rhs;
    sys.rhs = [&](double t, const VecX& y, VecX& f) {
      ++calls;
      inner(t, y, f);
    };
    auto integrator = make_integrator(method, tolerances(1e-8, 1e-2));
    VecX y = harmonic().exact(0);
    integrate(*integrator, sys, 0, y, 2.0);
    const IntegratorStats& s = integrator->stats();
    EXPECT_EQ(s.rhs_evaluations, calls) << method;
    EXPECT_GT(s.steps, 0) << method;
    if (method == "rk4") {
      EXPECT_EQ(calls, 3 * s.steps + s.steps + 1);  // 3 stages per step, accepted() at every point
    }
    if (method == "implicit") {
      EXPECT_GE(s.jacobian_evaluations, 1);
      EXPECT_GE(s.newton_iterations, 3 * s.steps);  // at least one per stage
    }
  }
}

// A trial step that reaches where f is not finite (here: y < −0.5, which big steps of y' = −50 y
// overshoot into) is shrunk and retried; the retries count as rejections.
TEST(Failure, NonFiniteTrialStepsShrinkAndRecover) {
  OdeSystem sys;
  sys.n = 1;
  sys.rhs = [](double, const VecX& y, VecX& f) { f[0] = y[0] < -0.5 ? std::nan("") : -50 * y[0]; };
  for (const std::string method : {"dopri5", "abm"}) {
    auto integrator = make_integrator(method, tolerances(1e-8, 1.0));
    VecX y = VecX::Ones(1);
    integrate(*integrator, sys, 0, y, 1.0);
    EXPECT_GE(integrator->stats().rejected, 1) << method;
    // y(1) = e^−50 ≈ 2e-22, so the error is absolute: within 10× atol on this decaying problem.
    EXPECT_LT(std::abs(y[0] - std::exp(-50.0)), 1e-7) << method;
  }
}

// implicit, when Newton cannot converge: stiff van der Pol (μ = 1000) from (2, 0), off its slow
// manifold, with h0 = 0.5 — longer than the whole slow phase can be taken in one step. The method
// refreshes J, halves the step until Newton converges, returns the shorter steps to the driver
// and doubles back. Reference: dopri5 at 1e-12. The SDIRK's error here is set by the initial layer
// (measured: 6.8e-6 relative with these retries, 6.2e-6 with a fixed h0 = 0.05 that never fails);
// 1e-4 still catches a step that went wrong, which leaves errors of order one.
TEST(Failure, ImplicitHalvesTheStepWhenNewtonFails) {
  OdeSystem vdp;
  vdp.n = 2;
  vdp.rhs = [](double, const VecX& y, VecX& f) { f << y[1], 1000 * ((1 - y[0] * y[0]) * y[1] - y[0]); };
  const VecX y0 = (VecX(2) << 2, 0).finished();
  const double T = 0.5;
  auto reference = make_integrator("dopri5", tolerances(1e-12));
  VecX y_ref = y0;
  integrate(*reference, vdp, 0, y_ref, T);

  IntegratorOptions o;
  o.h0 = 0.5;
  auto integrator = make_integrator("implicit", o);
  VecX y = y0;
  double shortest = kInf;
  double t = 0;
  integrator->accepted(vdp, t, y);
  while (t < T * (1 - 1e-12)) {
    shortest = std::min(shortest, integrator->step(vdp, t, y, T - t));
    integrator->accepted(vdp, t, y);
  }
  const IntegratorStats& s = integrator->stats();
  EXPECT_GT(s.rejected, 0);
  EXPECT_GT(s.jacobian_evaluations, 1);
  EXPECT_LE(shortest, o.h0 / 4);
  EXPECT_LT((y - y_ref).norm() / y_ref.norm(), 1e-4);
  std::printf("implicit on van der Pol: %ld steps (shortest %.3g), %ld rejected, %ld Jacobians, error %.2e\n", s.steps,
              shortest, s.rejected, s.jacobian_evaluations, (y - y_ref).norm() / y_ref.norm());
}

// Where f stays non-finite, or the solution runs into a singularity (y' = y², y = 1/(1 − t)),
// every method gives up with IntegrationError instead of looping or returning garbage.
TEST(Failure, IntegrationErrorWhenNoStepCanBeTaken) {
  OdeSystem nan_after_half;
  nan_after_half.n = 1;
  nan_after_half.rhs = [](double t, const VecX& y, VecX& f) { f[0] = t > 0.5 ? std::nan("") : -y[0]; };
  OdeSystem singular;
  singular.n = 1;
  singular.rhs = [](double, const VecX& y, VecX& f) { f[0] = y[0] * y[0]; };
  for (const std::string& method : kAllMethods) {
    for (const OdeSystem* sys : {&nan_after_half, &singular}) {
      auto integrator = make_integrator(method, tolerances(1e-8, 1e-2));
      VecX y = VecX::Ones(1);
      EXPECT_THROW(integrate(*integrator, *sys, 0, y, 2.0), IntegrationError) << method;
    }
  }
}

}  // namespace
}  // namespace loopsim
