#include "solver/mobility.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/gram_rank.hpp"
#include "solver/perturbation.hpp"

namespace loopsim {

namespace {

// Φ_q with rotation columns scaled by 1/L and unit-norm rows (header).
RowSparse scaled_jacobian(const Model& model, const VecX& q) {
  ConstraintWorkspace ws(model);
  RowSparse J = make_constraint_jacobian(model);
  VecX phi;
  evaluate_constraints(model, q, ws, phi, &J);
  const double L = characteristic_length(model);
  for (int r = 0; r < J.outerSize(); ++r) {
    double n2 = 0.0;
    for (RowSparse::InnerIterator it(J, r); it; ++it) {
      if (it.col() % 6 >= 3) it.valueRef() /= L;
      n2 += it.value() * it.value();
    }
    if (n2 > 0)
      for (RowSparse::InnerIterator it(J, r); it; ++it) it.valueRef() /= std::sqrt(n2);
  }
  return J;
}

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

}  // namespace

int constraint_rank(const Model& model, const VecX& q, double tolerance, std::vector<int>* redundant) {
  if (model.ncn() == 0) {
    if (redundant) redundant->clear();
    return 0;
  }
  const GramRank g = gram_rank(scaled_jacobian(model, q), tolerance);
  if (redundant) *redundant = g.redundant;
  return g.rank;
}

GenericRank generic_rank(const Model& model, const VecX& q, const MobilityOptions& options) {
  GenericRank g;
  g.rank_at_q = g.rank = constraint_rank(model, q, options.rank_tolerance, &g.redundant_rows);
  g.q_generic = q;
  // A rank already as large as Φ_q's size allows cannot be exceeded at another pose: no samples.
  if (g.rank >= std::min(model.ncn(), model.ngc())) return g;
  Perturbation perturb(0xC0FFEEu);
  const double L = characteristic_length(model);
  for (int k = 0; k < options.samples && model.ncn() > 0; ++k) {
    VecX qk = q;
    perturb.apply(qk, model.nb(), options.perturbation * L, options.perturbation);
    if (!assemble_positions(model, qk, options.assembly).converged) continue;
    std::vector<int> redundant;
    const int r = constraint_rank(model, qk, options.rank_tolerance, &redundant);
    if (r > g.rank) {
      g.rank = r;
      g.q_generic = qk;
      g.redundant_rows = std::move(redundant);
    }
  }
  return g;
}

MobilityReport analyze_mobility(const Model& model, const MobilityOptions& options) {
  MobilityReport rep;
  rep.ngc = model.ngc();
  rep.ncn = model.ncn();
  rep.dof_grubler = rep.ngc - rep.ncn;
  VecX q = forward_kinematics(model, options.pose);
  {
    ConstraintWorkspace ws(model);
    VecX phi;
    evaluate_constraints(model, q, ws, phi, nullptr);
    rep.zero_pose_residual = phi.size() ? phi.cwiseAbs().maxCoeff() : 0.0;
  }
  rep.assembly = assemble_positions(model, q, options.assembly);
  if (!rep.assembly.converged) {
    const int row = rep.assembly.worst_row;
    const int owner = model.row_owner_joint[row];
    const SourceLocation where = owner >= 0 ? model.joints[owner].where : model.couplings[-owner - 1].where;
    throw InputError(where, std::string("the mechanism cannot be assembled from its ") +
                                (options.pose.empty() ? "zero pose" : "given pose") + ": " + model.row_labels[row] +
                                " stays violated by " + fmt(rep.assembly.residual) + " after " +
                                std::to_string(rep.assembly.iterations) + " damped Newton steps");
  }
  rep.closed_at_zero = rep.zero_pose_residual <= options.assembly.tolerance;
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
