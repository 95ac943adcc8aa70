#include "sim/reactions.hpp"

#include <algorithm>

#include "dynamics/constraints.hpp"
#include "model/state.hpp"

namespace loopsim {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// −(Φ_q)_{R_j,b}ᵀ λ_{R_j}: the generalized constraint force of joint j's rows on body b.
Vec6 rows_force_on_body(const RowSparse& J, const Joint& joint, int b, const VecX& lambda) {
  Vec6 g = Vec6::Zero();
  for (int r = joint.first_row; r < joint.first_row + joint.rows; ++r) {
    const double l = lambda(r);
    if (l == 0.0) continue;
    for (RowSparse::InnerIterator it(J, r); it; ++it) {
      const int col = static_cast<int>(it.col());
      if (col / 6 == b) g(col % 6) -= it.value() * l;
    }
  }
  return g;
}

// The wrench of g (increment coordinates of body b) as a world force and a world torque about P.
void wrench_about(const VecX& q, int b, const Vec6& g, const Vec3& P, Vec3& F, Vec3& T) {
  const Transform X = body_pose(q, b);
  F = g.head<3>();
  T = X.R * g.tail<3>() - (P - X.p).cross(F);
}

JointReaction reaction_from_jacobian(const Model& model, int j, const VecX& q, const RowSparse& J, const VecX& lambda) {
  const Joint& joint = model.joints[j];
  JointReaction out;
  if (joint.body_s != kGround) {
    out.point = body_pose(q, joint.body_s) * joint.X_SJ.p;
    wrench_about(q, joint.body_s, rows_force_on_body(J, joint, joint.body_s, lambda), out.point, out.force, out.torque);
  } else {
    // The successor is the ground (X_SJ is in the world): the opposite of the wrench on the
    // predecessor, about the same point.
    out.point = joint.X_SJ.p;
    Vec3 F, T;
    wrench_about(q, joint.body_p, rows_force_on_body(J, joint, joint.body_p, lambda), out.point, F, T);
    out.force = -F;
    out.torque = -T;
  }
  return out;
}

}  // namespace

std::vector<JointReaction> joint_reactions(const Model& model, const std::vector<int>& joints, const VecX& q, const VecX& lambda) {
  ConstraintWorkspace ws(model);
  VecX phi;
  RowSparse J = make_constraint_jacobian(model);
  evaluate_constraints(model, q, ws, phi, &J);
  std::vector<JointReaction> out;
  out.reserve(joints.size());
  for (int j : joints) out.push_back(reaction_from_jacobian(model, j, q, J, lambda));
  return out;
}

JointReaction joint_reaction(const Model& model, int joint, const VecX& q, const VecX& lambda) {
  return joint_reactions(model, std::vector<int>{joint}, q, lambda).front();
}

std::vector<JointReaction> joint_reactions(const Model& model, const Effects& effects, const std::vector<int>& redundant_rows,
                                           const std::vector<int>& joints, double t, const VecX& q, const VecX& v,
                                           const VecX& z, LinearSolverKind linear) {
  Dynamics dynamics(model, effects, linear);
  std::vector<char> active(model.ncn(), 1);
  for (int r : redundant_rows) active[r] = 0;
  dynamics.kkt().set_active_rows(active);
  VecX vdot, lambda;
  dynamics.accelerations(t, q, v, z, vdot, lambda);
  return joint_reactions(model, joints, q, lambda);
}

std::vector<int> reaction_joints(const Model& model, const OutputSettings& outputs) {
  std::vector<int> joints;
  if (outputs.all_reactions) {
    for (size_t j = 0; j < model.joints.size(); ++j)
      if (model.joints[j].rows > 0) joints.push_back(static_cast<int>(j));  // floating joints have none
    return joints;
  }
  for (const auto& name : outputs.reactions) {
    const int j = model.find_joint(name);
    if (j < 0)
      throw InputError(outputs.where, "outputs.reactions names unknown joint '" + name + "' (not a moving joint or loop of " +
                                          model.file + ")");
    joints.push_back(j);
  }
  return joints;
}

ReactionsCsv::ReactionsCsv(Simulation& sim, const std::string& csv_path)
    : sim_(sim),
      model_(sim.model()),
      joints_(reaction_joints(sim.model(), sim.scene().outputs)),
      dynamics_(sim.model(), sim.effects(),
                sim.scene().solver.linear) {
  sync_redundant_rows();
  csv_ = std::make_unique<CsvFile>(csv_path);
  csv_->header(columns());
}

void ReactionsCsv::sync_redundant_rows() {
  if (synced_ && redundant_ == sim_.redundant_rows()) return;
  synced_ = true;
  redundant_ = sim_.redundant_rows();
  std::vector<char> active(model_.ncn(), 1);
  for (int r : redundant_) active[r] = 0;
  dynamics_.kkt().set_active_rows(active);
  dynamics_.factorized_at(VecX());  // the next solve factorizes with these rows
}

std::vector<std::string> ReactionsCsv::columns() const {
  std::vector<std::string> cols{"t"};
  for (int j : joints_)
    for (const char* c : {".fx", ".fy", ".fz", ".tx", ".ty", ".tz"}) cols.push_back(model_.joints[j].name + c);
  return cols;
}

std::vector<JointReaction> ReactionsCsv::evaluate(double t, const VecX& q, const VecX& v, const VecX& z) {
  sync_redundant_rows();
  dynamics_.accelerations(t, q, v, z, vdot_, lambda_);
  // After accelerations(), the workspace's Φ_q is the one at q (evaluated now or at the cached q,
  // which equals q).
  const RowSparse& J = dynamics_.workspace().J;
  std::vector<JointReaction> out;
  out.reserve(joints_.size());
  for (int j : joints_) out.push_back(reaction_from_jacobian(model_, j, q, J, lambda_));
  return out;
}

std::vector<double> ReactionsCsv::row(double t, const VecX& q, const VecX& v, const VecX& z) {
  std::vector<double> r{t};
  for (const JointReaction& x : evaluate(t, q, v, z)) r.insert(r.end(), {x.force.x(), x.force.y(), x.force.z(), x.torque.x(), x.torque.y(), x.torque.z()});
  return r;
}

void ReactionsCsv::sample(double t, const VecX& q, const VecX& v, const VecX& z) { csv_->row(row(t, q, v, z)); }

}  // namespace loopsim
