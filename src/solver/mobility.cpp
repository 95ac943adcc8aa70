#include "solver/mobility.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <sstream>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/perturbation.hpp"

namespace loopsim {

namespace {

MatX scaled_jacobian(const Model& model, const VecX& q) {
  ConstraintWorkspace ws(model);
  RowSparse J = make_constraint_jacobian(model);
  VecX phi;
  evaluate_constraints(model, q, ws, phi, &J);
  MatX D(J);
  const double L = characteristic_length(model);
  for (int b = 0; b < model.nb(); ++b) D.middleCols<3>(6 * b + 3) /= L;
  for (int r = 0; r < D.rows(); ++r) {
    const double n = D.row(r).norm();
    if (n > 0) D.row(r) /= n;
  }
  return D;
}

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

}  // namespace

int constraint_rank(const Model& model, const VecX& q, double tolerance, std::vector<int>* redundant) {
  if (model.ncn() == 0) return 0;
  const MatX D = scaled_jacobian(model, q);
  Eigen::BDCSVD<MatX> svd(D);
  const auto& s = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < s.size(); ++i)
    if (s(i) > tolerance * std::max(1.0, s(0))) ++rank;
  if (redundant) {
    // Modified Gram-Schmidt with re-orthogonalization over the rows in model order. The threshold
    // on the remaining norm of a unit row is √tol: Gram-Schmidt loses accuracy like √ε where the
    // SVD loses ε, so a row that the SVD resolves (σ > tol) keeps a remainder of order σ ≫ √tol
    // only for well-separated gaps; rank_consistency in the tests checks that both counts agree.
    redundant->clear();
    const double keep = std::sqrt(tolerance);
    MatX Q(D.cols(), 0);
    for (int r = 0; r < D.rows(); ++r) {
      VecX x = D.row(r).transpose();
      for (int pass = 0; pass < 2; ++pass) x -= Q * (Q.transpose() * x);
      const double n = x.norm();
      if (n > keep) {
        Q.conservativeResize(Eigen::NoChange, Q.cols() + 1);
        Q.col(Q.cols() - 1) = x / n;
      } else {
        redundant->push_back(r);
      }
    }
  }
  return rank;
}

GenericRank generic_rank(const Model& model, const VecX& q, const MobilityOptions& options) {
  GenericRank g;
  g.rank_at_q = g.rank = constraint_rank(model, q, options.rank_tolerance);
  g.q_generic = q;
  Perturbation perturb(0xC0FFEEu);
  const double L = characteristic_length(model);
  for (int k = 0; k < options.samples && model.ncn() > 0; ++k) {
    VecX qk = q;
    perturb.apply(qk, model.nb(), options.perturbation * L, options.perturbation);
    if (!assemble_positions(model, qk).converged) continue;
    const int r = constraint_rank(model, qk, options.rank_tolerance);
    if (r > g.rank) {
      g.rank = r;
      g.q_generic = qk;
    }
  }
  constraint_rank(model, g.q_generic, options.rank_tolerance, &g.redundant_rows);
  return g;
}

MobilityReport analyze_mobility(const Model& model, const MobilityOptions& options) {
  MobilityReport rep;
  rep.ngc = model.ngc();
  rep.ncn = model.ncn();
  rep.dof_grubler = rep.ngc - rep.ncn;
  VecX q = forward_kinematics(model);
  {
    ConstraintWorkspace ws(model);
    VecX phi;
    evaluate_constraints(model, q, ws, phi, nullptr);
    rep.zero_pose_residual = phi.size() ? phi.cwiseAbs().maxCoeff() : 0.0;
  }
  rep.assembly = assemble_positions(model, q);
  if (!rep.assembly.converged) {
    const int row = rep.assembly.worst_row;
    const int owner = model.row_owner_joint[row];
    const SourceLocation where = owner >= 0 ? model.joints[owner].where : model.couplings[-owner - 1].where;
    throw InputError(where, "the mechanism cannot be assembled from its zero pose: " + model.row_labels[row] +
                                " stays violated by " + fmt(rep.assembly.residual) + " after " +
                                std::to_string(rep.assembly.iterations) + " damped Newton steps");
  }
  rep.closed_at_zero = rep.zero_pose_residual <= AssemblyOptions{}.tolerance;
  rep.q_zero = q;
  const GenericRank g = generic_rank(model, q, options);
  rep.rank_at_zero = g.rank_at_q;
  rep.rank = g.rank;
  rep.dof_at_zero = rep.ngc - rep.rank_at_zero;
  rep.dof_rank = rep.ngc - rep.rank;
  rep.singular_at_zero = rep.rank_at_zero < rep.rank;
  rep.redundant_rows = g.redundant_rows;
  return rep;
}

}  // namespace loopsim
