// The four integrators behind make_integrator (integrator.hpp): classic RK4, Dormand–Prince 5(4),
// a variable-step Adams–Bashforth–Moulton PECE of order up to 4, and a 3-stage L-stable SDIRK.
//
// Shared protocol: accepted(sys, t, y) evaluates f(t, y) once and stores it (derivative()); step()
// refuses to run unless accepted() was called at the current t, starts from that derivative, and
// clears the flag, so every step starts from the driver's (possibly projected) y. Error tests use
// the norm of IntegratorOptions,
//   ‖e‖ = sqrt(mean_i (e_i / (atol + rtol·max(|y_i|, |y_new_i|)))²),
// and step-size proposals the usual controller (Hairer–Nørsett–Wanner I, §II.4)
//   h_new = h · clamp(0.9·‖err‖^(−1/(q+1)), 0.2, fac_max),
// with no growth on the step that follows a rejection.
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "solver/integrator.hpp"

namespace loopsim {
namespace {

constexpr double kSafety = 0.9;    // controller safety factor
constexpr double kFacMin = 0.2;    // largest shrink per rejection or per accepted step
constexpr int kMaxNonFinite = 10;  // consecutive trial steps with non-finite f before giving up

double scaled_rms(const VecX& e, const VecX& y0, const VecX& y1, double atol, double rtol) {
  if (e.size() == 0) return 0.0;
  const auto w = atol + rtol * y0.cwiseAbs().cwiseMax(y1.cwiseAbs()).array();
  return std::sqrt((e.array() / w).square().mean());
}

// " at t = …[, h = …]" for error messages (full precision for t, which locates the failure).
std::string at(double t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, " at t = %.17g", t);
  return buf;
}
std::string at(double t, double h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, ", h = %.3g", h);
  return at(t) + buf;
}

// The step to propose after accepting a step h with error norm err, for an error estimate that is
// O(h^(q+1)). `proposal` is the step the controller had asked for. A step the driver clipped
// (h < proposal, e.g. to land on an output time) leaves the proposal as it was: a shorter step's
// error says little about the proposal's (for a sliver it is rounding noise, which scaled up would
// collapse the proposal), and a proposal that turns out too long is corrected by a rejection.
double next_step(double h, double proposal, double err, int q, double fac_max, bool after_rejection) {
  if (h < proposal) return proposal;
  const double fac = err > 0.0 ? kSafety * std::pow(err, -1.0 / (q + 1)) : fac_max;
  return h * std::clamp(fac, kFacMin, after_rejection ? 1.0 : fac_max);
}

// State and checks shared by the four methods.
class IntegratorBase : public Integrator {
 public:
  explicit IntegratorBase(const IntegratorOptions& options) : opt_(options) {}
  const VecX& derivative() const override { return f_; }

 protected:
  // One counted call of the right-hand side; false when ydot is not finite.
  bool evaluate(const OdeSystem& sys, double t, const VecX& y, VecX& ydot) {
    ydot.resize(sys.n);
    ++stats_.rhs_evaluations;
    sys.rhs(t, y, ydot);
    return ydot.allFinite();
  }
  // The part of accepted() every method shares: f at the new starting point.
  void refresh(const OdeSystem& sys, double t, const VecX& y) {
    if (y.size() != sys.n) throw std::invalid_argument(name() + ": y has the wrong size");
    if (!evaluate(sys, t, y, f_)) throw IntegrationError(name() + ": f is not finite at the accepted point" + at(t));
    t_ready_ = t;
    ready_ = true;
  }
  // The preconditions of step().
  void begin_step(const OdeSystem& sys, double t, const VecX& y, double h_limit) {
    if (!ready_ || t != t_ready_) throw std::logic_error(name() + ": step() without accepted() at the current point");
    if (y.size() != sys.n) throw std::invalid_argument(name() + ": y has the wrong size");
    if (!(h_limit > 0.0)) throw std::invalid_argument(name() + ": h_limit must be positive");
    ready_ = false;
  }
  // A step below h_min is a failure when the method shrank it there; a shorter h_limit from the
  // driver (the sliver before an output time) is honoured, as long as it still advances t.
  void check_step_size(double t, double h, double h_requested) const {
    if (t + h == t || (h < opt_.h_min && h < h_requested))
      throw IntegrationError(name() + ": step size below h_min" + at(t, h));
  }

  IntegratorOptions opt_;
  VecX f_;  // f(t, y) at the last accepted point

 private:
  double t_ready_ = 0.0;
  bool ready_ = false;
};

// ---------------------------------------------------------------------------------------------
// rk4: the classic fourth-order Runge–Kutta method (Kutta 1901; Hairer–Nørsett–Wanner I, §II.1,
// Table 1.2, left), fixed step min(h0, h_limit). A fixed-step method cannot cure non-finite values
// by shrinking, so they raise IntegrationError at once.
class Rk4 final : public IntegratorBase {
 public:
  using IntegratorBase::IntegratorBase;
  std::string name() const override { return "rk4"; }
  void accepted(const OdeSystem& sys, double t, const VecX& y) override { refresh(sys, t, y); }

  double step(const OdeSystem& sys, double& t, VecX& y, double h_limit) override {
    begin_step(sys, t, y, h_limit);
    const double h = std::min(opt_.h0, h_limit);
    check_step_size(t, h, h);
    const VecX& k1 = f_;
    bool ok = evaluate(sys, t + 0.5 * h, y + (0.5 * h) * k1, k2_);
    ok = ok && evaluate(sys, t + 0.5 * h, y + (0.5 * h) * k2_, k3_);
    ok = ok && evaluate(sys, t + h, y + h * k3_, k4_);
    if (ok) y_new_ = y + (h / 6.0) * (k1 + 2.0 * k2_ + 2.0 * k3_ + k4_);
    if (!ok || !y_new_.allFinite()) throw IntegrationError("rk4: non-finite values" + at(t, h));
    y.swap(y_new_);
    t += h;
    ++stats_.steps;
    return h;
  }

 private:
  VecX k2_, k3_, k4_, y_new_;
};

// ---------------------------------------------------------------------------------------------
// dopri5: the Dormand–Prince (1980) 5(4) pair, coefficients from Hairer–Nørsett–Wanner I,
// Table 5.2. The fifth-order solution is propagated (local extrapolation) and the difference to the
// embedded fourth-order one is the error estimate (q = 4). The seventh stage is f at the new
// point, but the driver may project that point, so it is not reused (no FSAL): the next step's
// first stage is the derivative from accepted(), and a step costs 6 evaluations plus accepted()'s.
class Dopri5 final : public IntegratorBase {
 public:
  explicit Dopri5(const IntegratorOptions& options) : IntegratorBase(options), h_(options.h0) {}
  std::string name() const override { return "dopri5"; }
  void accepted(const OdeSystem& sys, double t, const VecX& y) override { refresh(sys, t, y); }

  double step(const OdeSystem& sys, double& t, VecX& y, double h_limit) override {
    static constexpr double c[7] = {0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1, 1};
    static constexpr double a[7][6] = {
        {},
        {1.0 / 5},
        {3.0 / 40, 9.0 / 40},
        {44.0 / 45, -56.0 / 15, 32.0 / 9},
        {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
        {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
        {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};  // last row = b
    // e = b − b̂, b̂ the weights of the embedded fourth-order solution.
    static constexpr double e[7] = {71.0 / 57600,      0,          -71.0 / 16695, 71.0 / 1920,
                                    -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

    begin_step(sys, t, y, h_limit);
    const double h_cap = std::min(h_limit, opt_.h_max);
    int non_finite = 0;
    bool rejected = false;
    for (;;) {
      const double h = std::min(h_, h_cap);
      check_step_size(t, h, h_cap);
      k_[0] = f_;
      bool ok = true;
      for (int i = 1; i < 7 && ok; ++i) {
        y_stage_ = y;
        for (int j = 0; j < i; ++j)
          if (a[i][j] != 0.0) y_stage_ += (h * a[i][j]) * k_[j];
        ok = evaluate(sys, t + c[i] * h, y_stage_, k_[i]);
      }
      // y_stage_ now holds the argument of the seventh stage: the fifth-order solution.
      double err = HUGE_VAL;
      if (ok) {
        err_.setZero(sys.n);
        for (int j = 0; j < 7; ++j)
          if (e[j] != 0.0) err_ += (h * e[j]) * k_[j];
        err = scaled_rms(err_, y, y_stage_, opt_.atol, opt_.rtol);
      }
      if (!std::isfinite(err)) {
        ++stats_.rejected;
        rejected = true;
        if (++non_finite > kMaxNonFinite) throw IntegrationError("dopri5: f keeps returning non-finite values" + at(t, h));
        h_ = kFacMin * h;
        continue;
      }
      if (err > 1.0) {
        ++stats_.rejected;
        rejected = true;
        h_ = h * std::max(kFacMin, kSafety * std::pow(err, -0.2));
        continue;
      }
      h_ = next_step(h, h_, err, 4, 5.0, rejected);
      y.swap(y_stage_);
      t += h;
      ++stats_.steps;
      return h;
    }
  }

 private:
  double h_;  // proposed next step
  std::array<VecX, 7> k_;
  VecX y_stage_, err_;
};

// ---------------------------------------------------------------------------------------------
// abm: variable-step Adams–Bashforth–Moulton in PECE mode, in the spirit of Shampine & Gordon's
// DE ("Computer Solution of ODEs", 1975) but with the order fixed at 4 once the history allows it.
//
// History: the derivatives f_0 … f_(k−1) at t_0 > t_1 > … (newest first), k ≤ 4; the order is k.
// Over [t_0, t_0 + h] the predictor integrates the polynomial through the k history values
// (Adams–Bashforth, order k), the corrector the polynomial through f(t_0 + h, y_pred) and the newest
// k − 1 history values (Adams–Moulton, order k). Their weights are the integrals of the Lagrange
// basis polynomials of the actual, non-uniform nodes (HNW I, §III.5). The local error of the
// corrector follows from the predictor–corrector difference by Milne's device: with
// D = ∫ Π (s − s_j) ds over each method's nodes, LTE_corr ≈ D_corr / (D_pred − D_corr)·(y_corr − y_pred)
// (for uniform steps and k = 4 the classic −19/270).
//
// After a start or restart the history holds one value, so the method ramps from order 1 to 4 as
// steps are accepted. A rejection keeps the history and recomputes the weights for the smaller
// step. The step may grow by at most 2× per step.
//
// step() pushes (t_0 + h, f(y_pred)) provisionally; accepted() replaces it by f at the driver's
// (possibly projected) y: the final E of PECE, which keeps the history consistent with y. Calling
// accepted() again at the same point replaces it again; calling it at any other time than the end
// of the last step restarts the method there.
class Abm final : public IntegratorBase {
 public:
  explicit Abm(const IntegratorOptions& options) : IntegratorBase(options), h_(options.h0) {}
  std::string name() const override { return "abm"; }

  void accepted(const OdeSystem& sys, double t, const VecX& y) override {
    refresh(sys, t, y);
    // The end of the last step, up to rounding of t by the driver (snapping to an output time).
    const double spacing = count_ >= 2 ? hist_[0].t - hist_[1].t : 0.0;
    const bool continues = count_ > 0 && std::abs(t - hist_[0].t) <= kSameTime * spacing;
    hist_[0] = {t, f_};
    if (!continues) {
      count_ = 1;
      h_ = opt_.h0;
    }
  }

  void restart(const OdeSystem& sys, double t, const VecX& y) override {
    count_ = 0;  // forget the history: accepted() starts the method at order 1 from here
    accepted(sys, t, y);
  }

  double step(const OdeSystem& sys, double& t, VecX& y, double h_limit) override {
    begin_step(sys, t, y, h_limit);
    const double h_cap = std::min(h_limit, opt_.h_max);
    int non_finite = 0;
    bool rejected = false;
    for (;;) {
      const double h = std::min(h_, h_cap);
      check_step_size(t, h, h_cap);
      const int k = count_;
      // Nodes in u = (s − t_0)/L, L the span of the step and the history used, so that they are
      // O(1) apart even when the driver asks for a step much shorter than the history's spacing.
      const double L = std::max(h, t - hist_[k - 1].t);
      const double r = h / L;
      std::array<double, kMaxOrder> pred_nodes{}, corr_nodes{}, wp{}, wc{};
      for (int j = 0; j < k; ++j) pred_nodes[j] = (hist_[j].t - t) / L;
      corr_nodes[0] = r;
      for (int j = 1; j < k; ++j) corr_nodes[j] = pred_nodes[j - 1];
      lagrange_weights(pred_nodes, k, r, wp);
      lagrange_weights(corr_nodes, k, r, wc);

      y_pred_ = y;
      for (int j = 0; j < k; ++j) y_pred_ += (L * wp[j]) * hist_[j].f;
      double err = HUGE_VAL;
      if (evaluate(sys, t + h, y_pred_, f_pred_)) {
        y_corr_ = y + (L * wc[0]) * f_pred_;
        for (int j = 1; j < k; ++j) y_corr_ += (L * wc[j]) * hist_[j - 1].f;
        const double d_pred = node_polynomial_integral(pred_nodes, k, r);
        const double d_corr = node_polynomial_integral(corr_nodes, k, r);
        lte_ = (d_corr / (d_pred - d_corr)) * (y_corr_ - y_pred_);
        err = scaled_rms(lte_, y, y_corr_, opt_.atol, opt_.rtol);
      }
      if (!std::isfinite(err)) {
        ++stats_.rejected;
        rejected = true;
        if (++non_finite > kMaxNonFinite) throw IntegrationError("abm: f keeps returning non-finite values" + at(t, h));
        h_ = kFacMin * h;
        continue;
      }
      if (err > 1.0) {
        ++stats_.rejected;
        rejected = true;
        h_ = h * std::max(kFacMin, kSafety * std::pow(err, -1.0 / (k + 1)));
        continue;
      }
      const bool clipped = h < h_;
      h_ = next_step(h, h_, err, k, 2.0, rejected);
      push(t + h, f_pred_, clipped);
      y.swap(y_corr_);
      t += h;
      ++stats_.steps;
      return h;
    }
  }

 private:
  static constexpr int kMaxOrder = 4;
  static constexpr double kSameTime = 1e-6;  // relative to the newest spacing of the history
  using Nodes = std::array<double, kMaxOrder>;
  struct Point {
    double t;
    VecX f;
  };

  // Monomial coefficients of Π_{j<m} (u − nodes[j]), skipping index `skip`.
  static std::array<double, kMaxOrder + 1> poly_from_roots(const Nodes& nodes, int m, int skip) {
    std::array<double, kMaxOrder + 1> c{};
    c[0] = 1.0;
    int degree = 0;
    for (int j = 0; j < m; ++j) {
      if (j == skip) continue;
      ++degree;
      for (int i = degree; i > 0; --i) c[i] = c[i - 1] - nodes[j] * c[i];
      c[0] *= -nodes[j];
    }
    return c;
  }
  static double integral_0_r(const std::array<double, kMaxOrder + 1>& c, double r) {
    double sum = 0.0, r_pow = r;
    for (int i = 0; i <= kMaxOrder; ++i, r_pow *= r) sum += c[i] * r_pow / (i + 1);
    return sum;
  }
  // ∫_0^r Π_{j<m} (u − nodes[j]) du.
  static double node_polynomial_integral(const Nodes& nodes, int m, double r) {
    return integral_0_r(poly_from_roots(nodes, m, -1), r);
  }
  // w[j] = ∫_0^r ℓ_j(u) du for the Lagrange basis ℓ_j of nodes[0 … m−1].
  static void lagrange_weights(const Nodes& nodes, int m, double r, Nodes& w) {
    for (int j = 0; j < m; ++j) {
      double denominator = 1.0;
      for (int i = 0; i < m; ++i)
        if (i != j) denominator *= nodes[j] - nodes[i];
      w[j] = integral_0_r(poly_from_roots(nodes, m, j), r) / denominator;
    }
  }

  // Adds the end of an accepted step to the history. A step the driver clipped to a small fraction
  // of the history's spacing (the remainder before an output time) replaces the newest point
  // instead, so that nodes never crowd together (interpolating through nearly coincident nodes
  // would amplify the noise in f, e.g. from projection).
  void push(double t, const VecX& f, bool clipped) {
    constexpr double kMinSpacing = 0.1;
    const bool crowded = clipped && count_ >= 2 && t - hist_[0].t < kMinSpacing * (hist_[0].t - hist_[1].t);
    if (!crowded) {
      std::rotate(hist_.begin(), hist_.end() - 1, hist_.end());
      count_ = std::min(count_ + 1, kMaxOrder);
    }
    hist_[0].t = t;
    hist_[0].f = f;
  }

  double h_;  // proposed next step
  std::array<Point, kMaxOrder> hist_{};
  int count_ = 0;  // valid entries of hist_ = the order of the next step
  VecX y_pred_, y_corr_, f_pred_, lte_;
};

// ---------------------------------------------------------------------------------------------
// implicit: Alexander's 3-stage, order-3, stiffly accurate and L-stable SDIRK (R. Alexander, SIAM
// J. Numer. Anal. 14, 1977; also in Hairer–Wanner II, §IV.6), with γ the root of
// 6γ³ − 18γ² + 9γ − 1 = 0 in (1/3, 1/2):
//     γ  | γ
//     τ  | τ − γ   γ            τ = (1 + γ)/2
//     1  | b1      b2     γ     b1 = −(6γ² − 16γ + 1)/4,  b2 = (6γ² − 20γ + 5)/4
//        | b1      b2     γ
// Fixed step min(h0, h_limit). Each stage Y_i = y + h Σ_{j<i} a_ij K_j + hγ f(t + c_i h, Y_i) is
// solved by simplified Newton with the iteration matrix I − hγJ, J a forward-difference Jacobian
// of f (increment √ε·max(|y_j|, 1)). J and the LU factors are kept across steps while Newton
// contracts well (rate θ ≤ 0.1); a slower step asks for a fresh J at the next step. K_i is
// recovered as (Y_i − y − h Σ a_ij K_j)/(hγ) without another evaluation, and y_new = Y_3.
// When Newton fails (diverging, too slow to converge within 10 iterations, non-finite values) the
// step is retried with a fresh Jacobian, then with half the step, down to h_min. The step taken is
// returned to the driver (which projects and calls accepted() before the next one) rather than
// completed with internal sub-steps; later steps double back to h0.
class Sdirk3 final : public IntegratorBase {
 public:
  explicit Sdirk3(const IntegratorOptions& options)
      : IntegratorBase(options), h_(options.h0), newton_rtol_(std::max(options.rtol, kRoundoffRtol)) {}
  std::string name() const override { return "implicit"; }

  void accepted(const OdeSystem& sys, double t, const VecX& y) override {
    refresh(sys, t, y);
    jacobian_here_ = false;
  }

  double step(const OdeSystem& sys, double& t, VecX& y, double h_limit) override {
    begin_step(sys, t, y, h_limit);
    const double h_requested = std::min(h_, h_limit);
    double h = h_requested;
    bool failed = false;
    for (;;) {
      check_step_size(t, h, h_requested);
      if (jac_.size() == 0 || (refresh_jacobian_ && !jacobian_here_)) evaluate_jacobian(sys, t, y);
      if (h != h_lu_) {
        lu_.compute(MatX::Identity(sys.n, sys.n) - (h * kGamma) * jac_);
        h_lu_ = h;
      }
      if (solve_stages(sys, t, y, h)) break;
      ++stats_.rejected;
      failed = true;
      if (!jacobian_here_) {
        refresh_jacobian_ = true;
      } else {
        h *= 0.5;
      }
    }
    // After a failure the reduced step is kept for the next step; then it doubles back to h0.
    h_ = failed ? h : std::min(opt_.h0, std::max(h_, 2.0 * h));
    y.swap(stage_);
    t += h;
    ++stats_.steps;
    return h;
  }

 private:
  static constexpr double kGamma = 0.43586652150845899942;
  static constexpr double kTau = (1.0 + kGamma) / 2.0;
  static constexpr double kB1 = -(6.0 * kGamma * kGamma - 16.0 * kGamma + 1.0) / 4.0;
  static constexpr double kB2 = (6.0 * kGamma * kGamma - 20.0 * kGamma + 5.0) / 4.0;
  static constexpr double kC[3] = {kGamma, kTau, 1.0};
  static constexpr double kA[3][2] = {{}, {kTau - kGamma}, {kB1, kB2}};
  static constexpr int kMaxNewton = 10;
  static constexpr double kNewtonTol = 1e-3;    // on the scaled norm of Newton's remaining error
  // Contraction rate above which J is re-evaluated at the next step. A Jacobian costs n
  // evaluations of f here, so it is treated as costly (Hairer & Wanner's RADAU5 advises 0.1 for
  // costly Jacobians, 0.001 for cheap ones).
  static constexpr double kRefreshTheta = 0.1;
  // Newton's relative tolerance is at least 10 ulp (kNewtonTol · kRoundoffRtol = 10 ε): tighter
  // updates are below the rounding noise of the residual and would never be reached.
  static constexpr double kRoundoffRtol = 1e4 * std::numeric_limits<double>::epsilon();

  void evaluate_jacobian(const OdeSystem& sys, double t, const VecX& y) {
    jac_.resize(sys.n, sys.n);
    y_pert_ = y;
    for (int j = 0; j < sys.n; ++j) {
      y_pert_[j] = y[j] + std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(std::abs(y[j]), 1.0);
      const double delta = y_pert_[j] - y[j];  // the increment actually represented
      if (!evaluate(sys, t, y_pert_, f_pert_))
        throw IntegrationError("implicit: f is not finite while differencing the Jacobian" + at(t));
      jac_.col(j) = (f_pert_ - f_) / delta;
      y_pert_[j] = y[j];
    }
    ++stats_.jacobian_evaluations;
    jacobian_here_ = true;
    refresh_jacobian_ = false;
    h_lu_ = 0.0;  // refactor
  }

  // All three stages at step h from (t, y); false when Newton fails. Leaves y_new in stage_.
  bool solve_stages(const OdeSystem& sys, double t, const VecX& y, double h) {
    double theta_max = 0.0;
    for (int i = 0; i < 3; ++i) {
      base_ = y;
      for (int j = 0; j < i; ++j) base_ += (h * kA[i][j]) * k_[j];
      stage_ = base_ + (h * kGamma) * (i == 0 ? f_ : k_[i - 1]);  // predictor: the last slope
      if (!newton(sys, t + kC[i] * h, y, h, theta_max)) return false;
      if (i < 2) k_[i] = (stage_ - base_) / (h * kGamma);
    }
    refresh_jacobian_ = theta_max > kRefreshTheta;
    return true;
  }

  // Simplified Newton for stage_ = base_ + hγ f(tc, stage_). Converged when the update, or the
  // error left after it as estimated from the contraction rate θ (θ/(1 − θ)·‖update‖, Hairer–Wanner
  // II, §IV.8), is below kNewtonTol in the scaled norm. Fails when diverging (θ ≥ 1), when θ is too
  // slow to get there within kMaxNewton iterations, or on non-finite values.
  bool newton(const OdeSystem& sys, double tc, const VecX& y, double h, double& theta_max) {
    double previous = 0.0;
    for (int it = 0; it < kMaxNewton; ++it) {
      ++stats_.newton_iterations;
      if (!evaluate(sys, tc, stage_, f_stage_)) return false;
      update_ = lu_.solve(base_ + (h * kGamma) * f_stage_ - stage_);
      if (!update_.allFinite()) return false;
      stage_ += update_;
      const double norm = scaled_rms(update_, y, stage_, opt_.atol, newton_rtol_);
      if (norm <= kNewtonTol) return true;
      if (it > 0) {
        const double theta = norm / previous;
        theta_max = std::max(theta_max, theta);
        if (theta >= 1.0) return false;
        const double left = theta / (1.0 - theta) * norm;
        if (left <= kNewtonTol) return true;
        if (std::pow(theta, kMaxNewton - 1 - it) * left > kNewtonTol) return false;
      }
      previous = norm;
    }
    return false;
  }

  double h_;  // next step: h0, or less after a Newton failure (doubling back to h0)
  double newton_rtol_;
  MatX jac_;
  Eigen::PartialPivLU<MatX> lu_;
  double h_lu_ = 0.0;            // the h that lu_ was factored for (0: none)
  bool jacobian_here_ = false;   // jac_ was evaluated at the current accepted point
  bool refresh_jacobian_ = false;
  std::array<VecX, 2> k_;
  VecX base_, stage_, f_stage_, update_, y_pert_, f_pert_;
};

void validate(const IntegratorOptions& o) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(o.h0)) throw std::invalid_argument("integrator options: h0 must be positive and finite");
  if (!(o.h_min >= 0.0) || !(o.h_max > 0.0) || o.h_min > o.h_max)
    throw std::invalid_argument("integrator options: need 0 <= h_min <= h_max, h_max > 0");
  if (!positive(o.atol) || !(std::isfinite(o.rtol) && o.rtol >= 0.0))
    throw std::invalid_argument("integrator options: need atol > 0 and rtol >= 0 (finite)");
}

}  // namespace

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind, const IntegratorOptions& options) {
  validate(options);
  switch (kind) {
    case IntegratorKind::Rk4: return std::make_unique<Rk4>(options);
    case IntegratorKind::Dopri5: return std::make_unique<Dopri5>(options);
    case IntegratorKind::Abm: return std::make_unique<Abm>(options);
    case IntegratorKind::Implicit: return std::make_unique<Sdirk3>(options);
  }
  throw std::invalid_argument("unknown integrator kind");
}

std::unique_ptr<Integrator> make_integrator(const std::string& name, const IntegratorOptions& options) {
  const auto kind = integrator_from_name(name);
  if (!kind) throw std::invalid_argument("unknown integrator '" + name + "' (expected rk4, dopri5, abm or implicit)");
  return make_integrator(*kind, options);
}

}  // namespace loopsim
