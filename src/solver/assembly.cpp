#include "solver/assembly.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "model/state.hpp"
#include "solver/perturbation.hpp"

namespace loopsim {

double characteristic_length(const Model& model) {
  double L = 0.0;
  // Offsets on the ground are positions in the world, not sizes of a body: a chain of N pins on
  // the ground 1 m apart would read as N metres (and, as the rotation scale of the rank analysis,
  // made every loop row of the N = 10 000 four-bar chain look dependent).
  for (const auto& t : model.terms) {
    if (t.bodies[0] != kGround) L = std::max(L, t.s_i.norm());
    if (t.bodies[1] != kGround) L = std::max(L, t.s_j.norm());
    L = std::max(L, t.length);
  }
  return L > 1e-9 ? L : 1.0;
}

namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Triplets = std::vector<Eigen::Triplet<double>>;

double max_abs(const VecX& v, int* where = nullptr) {
  if (v.size() == 0) {
    if (where) *where = -1;
    return 0.0;
  }
  Eigen::Index i;
  const double m = v.cwiseAbs().maxCoeff(&i);
  if (where) *where = static_cast<int>(i);
  return m;
}

// A nonlinear least-squares problem for the damped Gauss–Newton driver below: a residual r(x) with
// its sparse Jacobian (as triplets), the increment metric W⁻¹ (diagonal), x ← x ⊞ δx, and a
// deterministic perturbation to leave a saddle.
struct LeastSquares {
  VecX w_inv;
  std::function<void(const VecX& x, VecX& r, Triplets* J)> evaluate;
  std::function<void(VecX& x, const VecX& dx)> apply;
  std::function<void(VecX& x)> perturb;
  // The rounding floor of max |r_i| at x (numerics.hpp): what evaluating the rows in double can
  // resolve. A long chain's rows sit kilometres from the origin, where 1e-12 m is below it.
  std::function<double(const VecX& x)> floor;
};

struct LeastSquaresResult {
  bool converged = false;
  int iterations = 0, restarts = 0;
  double residual = 0.0;  // max |r_i|
  int worst = -1;
};

// Damped Gauss–Newton (Levenberg–Marquardt) on ½‖r‖² with the minimum-W-norm step
//     δx = −W⁻¹ Jᵀ (J W⁻¹ Jᵀ + μ s I)⁻¹ r,   s the largest diagonal of J W⁻¹ Jᵀ,
// factored sparse (LDLᵀ with AMD), so the cost follows the rows' coupling, not their number
// squared. μ adapts by the gain ratio (Nielsen: shrink after a good step, double after a bad one);
// a stall (a saddle of ‖r‖², e.g. a straight chain that must fold) is left by a perturbation and a
// restart. Converged when max |r_i| ≤ tolerance + the rows' rounding floor at x.
LeastSquaresResult damped_gauss_newton(const LeastSquares& p, VecX& x, double tolerance, int max_iterations,
                                       int max_restarts) {
  LeastSquaresResult res;
  Triplets t;
  VecX r, r_trial, x_trial, dx;
  SpMat J;
  const int n = static_cast<int>(p.w_inv.size());
  auto evaluate = [&](const VecX& at, VecX& out, bool with_jacobian) {
    t.clear();
    p.evaluate(at, out, with_jacobian ? &t : nullptr);
    if (with_jacobian) {
      J.resize(out.size(), n);
      J.setFromTriplets(t.begin(), t.end());
    }
  };
  auto met = [&](const VecX& at) { return res.residual <= tolerance || (p.floor && res.residual <= tolerance + p.floor(at)); };
  evaluate(x, r, true);
  res.residual = max_abs(r, &res.worst);
  if (r.size() == 0 || met(x)) {
    res.converged = true;
    return res;
  }
  Eigen::SimplicialLDLT<SpMat> ldlt;
  double mu = 1e-3, nu = 2.0, best = res.residual;
  int since_progress = 0;
  bool analyzed = false;
  std::vector<int> pattern_outer, pattern_inner;
  for (res.iterations = 0; res.iterations < max_iterations; ++res.iterations) {
    const SpMat JW = J * p.w_inv.asDiagonal();
    SpMat A = JW * J.transpose();
    // Marquardt's damping, relative to each row's own diagonal: relative to the largest one (a
    // slender bar's axial rotation, 1/J' = 1e6) it swamped the point rows of a long chain, whose
    // steps then shrank to nothing. A row without any entry gets the unit floor.
    VecX diag = A.diagonal();
    for (int k = 0; k < diag.size(); ++k) diag(k) = mu * (diag(k) > 0.0 ? diag(k) : 1.0);
    A += SpMat(diag.asDiagonal());
    // The pattern of J, hence of A, is normally the same at every iteration: the symbolic analysis
    // (AMD) is redone only when it changes.
    const bool same = analyzed && static_cast<size_t>(A.nonZeros()) == pattern_inner.size() &&
                      std::equal(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1, pattern_outer.begin()) &&
                      std::equal(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros(), pattern_inner.begin());
    if (!same) {
      ldlt.analyzePattern(A);
      pattern_outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1);
      pattern_inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
      analyzed = true;
    }
    ldlt.factorize(A);
    const VecX y = ldlt.solve(r);
    dx = -(JW.transpose() * y);
    x_trial = x;
    p.apply(x_trial, dx);
    evaluate(x_trial, r_trial, false);
    const double f = r.squaredNorm(), f_trial = r_trial.squaredNorm();
    // Gain ratio: actual over predicted decrease of ½‖r‖² for the damped linear model.
    const double predicted = f - (r + J * dx).squaredNorm();
    const double rho = predicted > 0 && ldlt.info() == Eigen::Success ? (f - f_trial) / predicted : -1.0;
    if (f_trial < f && rho > 0) {
      x = x_trial;
      evaluate(x, r, true);
      mu = std::max(mu * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)), 1e-15);
      nu = 2.0;
      res.residual = max_abs(r, &res.worst);
      if (met(x)) {
        res.converged = true;
        ++res.iterations;
        return res;
      }
    } else {
      mu *= nu;
      nu *= 2.0;
    }
    if (res.residual < 0.5 * best) {
      best = res.residual;
      since_progress = 0;
    } else if (++since_progress > 40 || mu > 1e12) {
      if (res.restarts >= max_restarts) break;
      ++res.restarts;
      p.perturb(x);
      evaluate(x, r, true);
      res.residual = max_abs(r, &res.worst);
      best = res.residual;
      since_progress = 0;
      mu = 1e-3;
      nu = 2.0;
    }
  }
  return res;
}

// Φ (with the drivers' motion) stacked with the held coordinates' residuals, and their Jacobian
// with respect to the body increments (the Cartesian coordinates).
class CartesianResidual {
 public:
  CartesianResidual(const Model& m, const std::vector<CoordinateTarget>& hold, const std::vector<DriverMotion>& drivers)
      : m_(m), hold_(hold), ws_(m), J_(make_constraint_jacobian(m)) {
    if (!drivers.empty()) ws_.drivers = drivers;
  }
  // Rows beyond ncn are the held coordinates, in order.
  void operator()(const VecX& q, VecX& r, Triplets* t) {
    evaluate_constraints(m_, q, ws_, phi_, t ? &J_ : nullptr);
    r.resize(m_.ncn() + static_cast<int>(hold_.size()));
    r.head(m_.ncn()) = phi_;
    if (t)
      for (int row = 0; row < J_.outerSize(); ++row)
        for (RowSparse::InnerIterator it(J_, row); it; ++it) t->emplace_back(row, static_cast<int>(it.col()), it.value());
    for (size_t k = 0; k < hold_.size(); ++k) {
      const int row = m_.ncn() + static_cast<int>(k);
      const Joint& j = m_.joints[hold_[k].joint];
      Eigen::Matrix<double, 1, 6> gp, gs;
      r(row) = joint_coordinate(m_, hold_[k].joint, q, hold_[k].value, &gp, &gs) - hold_[k].value;
      if (!t) continue;
      for (int c = 0; c < 6; ++c) {
        if (j.body_p != kGround) t->emplace_back(row, 6 * j.body_p + c, gp(c));
        if (j.body_s != kGround) t->emplace_back(row, 6 * j.body_s + c, gs(c));
      }
    }
  }
  void reset_references() { ws_.angle_reference.assign(ws_.angle_reference.size(), std::numeric_limits<double>::quiet_NaN()); }

 private:
  const Model& m_;
  const std::vector<CoordinateTarget>& hold_;
  ConstraintWorkspace ws_;
  RowSparse J_;
  VecX phi_;
};

// The tree's scalar joint coordinates θ (revolute, continuous, prismatic tree joints that are not
// held) and the poses they give: every other tree joint keeps the motion it has in the starting q
// (floating and planar joints, held joints at their held value), so the tree joints hold exactly
// and only the rows that close loops (loops, couplings, drivers) and the held loop coordinates
// remain as residuals: a joint-space Gauss–Newton, as a tree-based simulator assembles.
class JointSpace {
 public:
  JointSpace(const Model& m, const VecX& q0, const std::vector<CoordinateTarget>& hold,
             const std::vector<DriverMotion>& drivers)
      : m_(m), ws_(m), J_(make_constraint_jacobian(m)) {
    if (!drivers.empty()) ws_.drivers = drivers;
    const int nt = static_cast<int>(m.tree_joints.size());
    column_.assign(nt, -1);
    frozen_.resize(nt);
    std::vector<double> held_value(m.joints.size(), std::numeric_limits<double>::quiet_NaN());
    for (const auto& h : hold) held_value[h.joint] = h.value;
    // Starting link poses, for the motion of every joint that does not move here.
    const std::vector<Transform> X = link_poses(m, q0);
    for (int k : m.tree_order) {
      const JointSpec& js = m.tree_joints[k];
      const int parent = m.find_link(js.parent), child = m.find_link(js.child);
      frozen_[k] = (X[parent] * js.X_PJ).inverse() * X[child];  // the joint's motion at q0
      const int j = m.joint_of_tree_joint[k];
      if (j < 0 || !has_scalar_coordinate(m.joints[j].type)) continue;
      if (std::isfinite(held_value[j])) {
        frozen_[k] = joint_motion(js.type, js.axis, held_value[j]);
        continue;
      }
      column_[k] = static_cast<int>(theta0_.size());
      joint_of_column_.push_back(k);
      theta0_.push_back(joint_coordinate(m, j, q0, std::numeric_limits<double>::quiet_NaN()));
    }
    std::vector<char> driver_row(m.ncn(), 0);
    for (const Driver& d : m.drivers) driver_row[d.row] = 1;
    for (int r = 0; r < m.ncn(); ++r) {
      const int owner = m.row_owner_joint[r];
      if (owner < 0 || m.joints[owner].is_loop || driver_row[r]) {
        rows_.push_back(r);
        result_row_.push_back(r);
      }
    }
    for (size_t h = 0; h < hold.size(); ++h)
      if (m.joints[hold[h].joint].is_loop) {
        loop_holds_.push_back(hold[h]);
        result_row_.push_back(m.ncn() + static_cast<int>(h));
      }
    // The scalar joints above each body (its path to the root), for the Jacobian of the rows'
    // bodies only (a deep chain without loops costs nothing here).
    ancestors_.resize(m.nb());
    std::vector<char> needed(m.nb(), 0);
    for (int r : rows_)
      for (int a = m.row_ptr[r]; a < m.row_ptr[r + 1]; ++a) needed[m.row_bodies[a]] = 1;
    for (const auto& h : loop_holds_)
      for (int b : {m.joints[h.joint].body_p, m.joints[h.joint].body_s})
        if (b != kGround) needed[b] = 1;
    for (int b = 0; b < m.nb(); ++b) {
      if (!needed[b]) continue;
      for (int l = m.find_link(m.bodies[b].name); l >= 0 && m.links[l].parent_joint >= 0;) {
        const int k = m.links[l].parent_joint;
        if (column_[k] >= 0) ancestors_[b].push_back(k);
        l = m.find_link(m.tree_joints[k].parent);
      }
    }
  }

  bool useful() const { return !theta0_.empty() && (!rows_.empty() || !loop_holds_.empty()); }
  int size() const { return static_cast<int>(theta0_.size()); }
  VecX theta0() const { return Eigen::Map<const VecX>(theta0_.data(), size()); }
  // The row of a residual in AssemblyResult terms: a row of Φ, or ncn + the index of a held coordinate.
  int result_row(int k) const { return k >= 0 ? result_row_[k] : -1; }

  // Metric: a revolute coordinate weighs like an arc of the characteristic length; its scale (for
  // perturbations) is 1 rad, a slider's L.
  bool slider(int c) const { return m_.tree_joints[joint_of_column_[c]].type == JointType::Prismatic; }
  VecX w_inv(double L) const {
    VecX w(size());
    for (int c = 0; c < size(); ++c) w(c) = slider(c) ? 1.0 : 1.0 / (L * L);
    return w;
  }

  VecX poses(const VecX& theta, std::vector<Transform>* X_out = nullptr) const {
    std::vector<Transform> X(m_.links.size());
    X[m_.root_link] = Transform::identity();
    for (int k : m_.tree_order) {
      const JointSpec& js = m_.tree_joints[k];
      const int parent = m_.find_link(js.parent), child = m_.find_link(js.child);
      const Transform motion = column_[k] >= 0 ? joint_motion(js.type, js.axis, theta(column_[k])) : frozen_[k];
      X[child] = X[parent] * js.X_PJ * motion;
    }
    VecX q(m_.nq());
    for (int b = 0; b < m_.nb(); ++b) {
      const int top = m_.find_link(m_.bodies[b].name);
      set_body_pose(q, b, X[top] * m_.links[top].X_BL.inverse());
    }
    if (X_out) *X_out = std::move(X);
    return q;
  }

  // Residual rows (the loop-closing rows of Φ, then the held loop coordinates) at θ, and their
  // Jacobian ∂r/∂θ = Φ_q · ∂q/∂θ: a unit rate of joint k moves every body b below it by the twist
  // (a × (r_b − p), A_bᵀ a) for a revolute about the world axis a through p, (a, 0) for a slider.
  void operator()(const VecX& theta, VecX& r, Triplets* t) {
    std::vector<Transform> X;
    const VecX q = poses(theta, &X);
    evaluate_constraints(m_, q, ws_, phi_, t ? &J_ : nullptr);
    r.resize(static_cast<int>(rows_.size() + loop_holds_.size()));
    for (size_t i = 0; i < rows_.size(); ++i) r(static_cast<int>(i)) = phi_(rows_[i]);
    std::vector<Vec3> axis(m_.tree_joints.size()), point(m_.tree_joints.size());
    if (t)
      for (int k : m_.tree_order)
        if (column_[k] >= 0) {
          const JointSpec& js = m_.tree_joints[k];
          const Transform X_WJ = X[m_.find_link(js.parent)] * js.X_PJ;
          axis[k] = X_WJ.R * js.axis.normalized();
          point[k] = X_WJ.p;
        }
    // One 1×6 row block on body b, spread over the joints above b.
    auto add = [&](int row, int b, const Eigen::Matrix<double, 1, 6>& g) {
      if (b == kGround) return;
      const Transform Xb = body_pose(q, b);
      for (int k : ancestors_[b]) {
        const bool slide = m_.tree_joints[k].type == JointType::Prismatic;
        const Vec3 dr = slide ? axis[k] : Vec3(axis[k].cross(Xb.p - point[k]));
        const Vec3 dth = slide ? Vec3::Zero() : Vec3(Xb.R.transpose() * axis[k]);
        t->emplace_back(row, column_[k], g.head<3>().dot(dr) + g.tail<3>().dot(dth));
      }
    };
    if (t)
      for (size_t i = 0; i < rows_.size(); ++i) {
        const int row = rows_[i];
        const double* v = J_.valuePtr() + J_.outerIndexPtr()[row];
        for (int a = m_.row_ptr[row]; a < m_.row_ptr[row + 1]; ++a, v += 6)
          add(static_cast<int>(i), m_.row_bodies[a], Eigen::Map<const Eigen::Matrix<double, 1, 6>>(v));
      }
    for (size_t k = 0; k < loop_holds_.size(); ++k) {
      const int row = static_cast<int>(rows_.size() + k);
      const Joint& j = m_.joints[loop_holds_[k].joint];
      Eigen::Matrix<double, 1, 6> gp, gs;
      r(row) = joint_coordinate(m_, loop_holds_[k].joint, q, loop_holds_[k].value, &gp, &gs) - loop_holds_[k].value;
      if (!t) continue;
      add(row, j.body_p, gp);
      add(row, j.body_s, gs);
    }
  }

 private:
  const Model& m_;
  ConstraintWorkspace ws_;
  RowSparse J_;
  VecX phi_;
  std::vector<int> column_;            // tree joint -> θ index, or -1
  std::vector<int> joint_of_column_;   // θ index -> tree joint
  std::vector<Transform> frozen_;      // motion of the tree joints that do not move
  std::vector<double> theta0_;
  std::vector<int> rows_;              // rows of Φ that the tree does not satisfy by construction
  std::vector<CoordinateTarget> loop_holds_;
  std::vector<int> result_row_;        // per residual: row of Φ or ncn + hold index
  std::vector<std::vector<int>> ancestors_;
};

}  // namespace

AssemblyResult assemble_positions(const Model& model, VecX& q, const AssemblyOptions& options,
                                  const std::vector<CoordinateTarget>& hold) {
  AssemblyResult res;
  const double L = characteristic_length(model);
  ConstraintWorkspace rounding_ws(model);
  if (!options.drivers.empty()) rounding_ws.drivers = options.drivers;
  VecX rounding;
  const auto rounding_floor = [&](const VecX& at) {
    evaluate_constraint_rounding(model, at, rounding_ws, rounding);
    return rounding.size() ? rounding.maxCoeff() : 0.0;
  };
  // 1. Close the loops in joint space from the given pose: the tree joints hold exactly, so only
  //    the loops can stay open, and a failure names one of them.
  JointSpace js(model, q, hold, options.drivers);
  AssemblyResult joint_failure;
  VecX q_start = q;
  if (js.useful()) {
    VecX theta = js.theta0();
    Perturbation perturb(0x5eed1234u);
    LeastSquares p;
    p.w_inv = js.w_inv(L);
    p.evaluate = [&](const VecX& th, VecX& r, Triplets* t) { js(th, r, t); };
    p.apply = [](VecX& th, const VecX& d) { th += d; };
    p.floor = [&](const VecX& th) { return rounding_floor(js.poses(th)); };
    p.perturb = [&](VecX& th) {
      for (int c = 0; c < th.size(); ++c) th(c) += 0.05 * perturb.uniform() * (js.slider(c) ? L : 1.0);
    };
    const LeastSquaresResult jr = damped_gauss_newton(p, theta, options.tolerance, options.max_iterations, options.max_restarts);
    res.iterations += jr.iterations;
    res.restarts += jr.restarts;
    if (jr.converged) {
      q = js.poses(theta);
    } else {
      joint_failure.residual = jr.residual;
      joint_failure.worst_row = js.result_row(jr.worst);
    }
  }
  // 2. Every row in the Cartesian coordinates (what Eqs. 17/21/23 see), from there (or, when the
  //    joint-space phase did not close the loops, from the given pose): the tree joints that phase
  //    could not move (floating bases with loops to the ground) and the last digits.
  if (joint_failure.worst_row >= 0) q = q_start;
  CartesianResidual residual(model, hold, options.drivers);
  Perturbation perturb(0x5eed1234u);
  LeastSquares p;
  p.w_inv.resize(model.ngc());
  for (int b = 0; b < model.nb(); ++b) p.w_inv.segment<6>(6 * b) << 1, 1, 1, 1 / (L * L), 1 / (L * L), 1 / (L * L);
  p.evaluate = [&](const VecX& x, VecX& r, Triplets* t) { residual(x, r, t); };
  p.apply = [](VecX& x, const VecX& d) { apply_increment(x, d); };
  p.floor = rounding_floor;
  p.perturb = [&](VecX& x) {
    perturb.apply(x, model.nb(), 0.05 * L, 0.05);
    residual.reset_references();
  };
  const LeastSquaresResult cr = damped_gauss_newton(p, q, options.tolerance, options.max_iterations, options.max_restarts);
  res.converged = cr.converged;
  res.iterations += cr.iterations;
  res.restarts += cr.restarts;
  res.residual = cr.residual;
  res.worst_row = cr.worst;
  // When both fail, the joint-space phase's residual says which loop stays open (its tree joints
  // were exact); the Cartesian one spreads the misfit over every row.
  if (!res.converged && joint_failure.worst_row >= 0) {
    res.residual = joint_failure.residual;
    res.worst_row = joint_failure.worst_row;
  }
  return res;
}

double assemble_velocities(const Model& model, const VecX& q, const std::vector<CoordinateTarget>& rates, VecX& v,
                           const std::vector<DriverMotion>& drivers) {
  const int n = model.ngc(), m = model.ncn() + static_cast<int>(rates.size());
  v = VecX::Zero(n);
  if (m == 0 || n == 0) return 0.0;
  ConstraintWorkspace ws(model);
  if (!drivers.empty()) ws.drivers = drivers;
  RowSparse J = make_constraint_jacobian(model);
  VecX phi, nu;
  evaluate_constraints(model, q, ws, phi, &J);
  evaluate_velocity_rhs(model, ws, nu);
  Triplets t;
  for (int row = 0; row < J.outerSize(); ++row)
    for (RowSparse::InnerIterator it(J, row); it; ++it) t.emplace_back(row, static_cast<int>(it.col()), it.value());
  VecX b = VecX::Zero(m);
  b.head(model.ncn()) = nu;
  for (size_t k = 0; k < rates.size(); ++k) {
    const int row = model.ncn() + static_cast<int>(k);
    const Joint& j = model.joints[rates[k].joint];
    Eigen::Matrix<double, 1, 6> gp, gs;
    joint_coordinate(model, rates[k].joint, q, std::numeric_limits<double>::quiet_NaN(), &gp, &gs);
    for (int c = 0; c < 6; ++c) {
      if (j.body_p != kGround) t.emplace_back(row, 6 * j.body_p + c, gp(c));
      if (j.body_s != kGround) t.emplace_back(row, 6 * j.body_s + c, gs(c));
    }
    b(row) = rates[k].value;
  }
  SpMat A(m, n);
  A.setFromTriplets(t.begin(), t.end());
  // Least kinetic energy: v = M⁻¹ Aᵀ y with (A M⁻¹ Aᵀ) y = b, M per body (a singular J' —
  // planar idealizations — regularized like the KKT's, 1e-12 of the body's largest entry). Redundant
  // rows make A M⁻¹ Aᵀ singular: it is regularized by 1e-10 of its (unit, scaled) diagonal and refined, so
  // a consistent b is met to rounding and an inconsistent one (rates that contradict the
  // constraints) leaves the residual that is returned.
  Triplets mt;
  for (int i = 0; i < model.nb(); ++i) {
    const Body& body = model.bodies[i];
    Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
    M.topLeftCorner<3, 3>() = body.mass * Mat3::Identity();
    M.bottomRightCorner<3, 3>() = body.inertia;
    M.diagonal().array() += 1e-12 * M.diagonal().maxCoeff();
    const Eigen::Matrix<double, 6, 6> Mi = M.inverse();
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c)
        if (Mi(r, c) != 0.0) mt.emplace_back(6 * i + r, 6 * i + c, Mi(r, c));
  }
  SpMat Minv(n, n);
  Minv.setFromTriplets(mt.begin(), mt.end());
  const SpMat MAt = Minv * A.transpose();
  // Jacobi-scaled: S = D (A M⁻¹ Aᵀ) D with D = diag(A M⁻¹ Aᵀ)^-½, so every row has unit diagonal.
  // Unscaled, the rows on a slender bar's axial rotation (1/J' = 10⁶) set the regularization for
  // all, and on the 201-body four-bar chain it swamped the chain's soft modes (eigenvalues ~1e-4
  // of the point rows' scale): the refinement stalled with the initial velocities 1.4e-3 off.
  SpMat S = A * MAt;
  VecX d = S.diagonal();
  for (int k = 0; k < m; ++k) d(k) = d(k) > 0.0 ? 1.0 / std::sqrt(d(k)) : 1.0;
  S = d.asDiagonal() * S * d.asDiagonal();
  SpMat identity(m, m);
  identity.setIdentity();
  S += 1e-10 * identity;
  Eigen::SimplicialLDLT<SpMat> ldlt(S);
  VecX r = b;
  double previous = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 20 && ldlt.info() == Eigen::Success; ++k) {
    const VecX z = ldlt.solve(d.asDiagonal() * r);
    v += MAt * (d.asDiagonal() * z);
    r = b - A * v;
    const double now = max_abs(r);
    if (!(now < 0.5 * previous)) break;
    previous = now;
  }
  return max_abs(b - A * v);
}

}  // namespace loopsim
