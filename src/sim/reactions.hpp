// Joint reactions (`outputs.reactions: all | [names]` → reactions.csv): the wrench each joint's
// constraint rows transmit, from the multipliers of Eq. 23.
//
// Sign convention. M v̇ + Φ_qᵀ λ = Q, so the constraint force of the rows R_j of joint j on body b
// is −(Φ_q)_{R_j,b}ᵀ λ_{R_j}, in b's increment coordinates (δr, δθ): a world force F (first 3)
// and a torque n' in b's axes about b's COM (last 3). The reaction reported for a joint is
//
//   the wrench that the PREDECESSOR exerts on the SUCCESSOR through the joint
//   (a tree joint's child, a loop's <successor>),
//
//   force  F                                   world frame, N
//   torque T = A_s n' − (p_J − r_s) × F         world frame, N·m, about p_J
//
// with r_s the successor's COM and p_J the origin of the successor's joint frame (X_SJ: the child
// link frame of a tree joint, the <successor><origin> of a loop) at the current pose. For the
// joints whose two frames coincide (revolute, spherical, universal, fixed) this is the joint's
// point; for prismatic, cylindrical, planar and distance joints the frames separate and the
// successor's one is used. The wrench on the predecessor is the opposite one: −F exactly (every
// row is unchanged by a common translation of the two bodies), and −T about the same point up to
// (P_s − P_p) × F_point, F_point the force of the joint's point-coincidence rows and P_s − P_p
// their violation — zero on the constraint manifold (positions are projected to π ≤
// projection_tolerance after every step; output samples between steps are interpolated, so
// they are off it by the interpolation error). When the successor is the ground, the reaction is
// computed on the predecessor and negated.
//
// What is included: the joint's own constraint rows [first_row, first_row + rows). Not included:
// a <driver> row on the joint (its actuation effort), coupling and mimic rows (owned by the
// coupling), and applied forces along the joint's free coordinates (scene loads, <dynamics
// damping>): those are forces of elements, not reactions of the joint.
//
// Redundant rows (switched off at assembly, Simulation::redundant_rows()) have λ = 0. The split
// of the reaction among rows that depend on each other is not unique (any split solves Eq. 23),
// but the total wrench they transmit together is, and so is the total constraint wrench on every
// body (M v̇ − Q). loopsim's split is the one in which the rows kept carry it all: a component
// along a redundant direction is therefore one valid split, not a measurable one (for a planar
// loop written in 3D, the out-of-plane forces and moments of its joints are statically
// indeterminate: a rigid model cannot say how they share them). Rows that are not redundant give
// unique reactions.
//
// Columns of reactions.csv: t, then per joint <joint>.fx, .fy, .fz (N), .tx, .ty, .tz (N·m).
// Each sample solves Eq. 23 once more in a Dynamics of its own (as VehicleChannels does): the
// simulation's caches and counters are untouched.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "dynamics/effects.hpp"
#include "io/csv_outputs.hpp"
#include "sim/simulation.hpp"
#include "solver/dynamics.hpp"

namespace loopsim {

struct JointReaction {
  Vec3 force = Vec3::Zero();   // on the successor, world frame (N)
  Vec3 torque = Vec3::Zero();  // on the successor about `point`, world frame (N·m)
  Vec3 point = Vec3::Zero();   // origin of the successor's joint frame, world (m)
};

// From the multipliers λ (ncn) of Eq. 23 at q: pure. Φ_q is evaluated here.
JointReaction joint_reaction(const Model& model, int joint, const VecX& q, const VecX& lambda);
std::vector<JointReaction> joint_reactions(const Model& model, const std::vector<int>& joints, const VecX& q, const VecX& lambda);

// At (t, q, v, z): solves Eq. 23 with the given rows switched off (Simulation::redundant_rows())
// in a Dynamics of its own, then the reactions of `joints` (indices in Model::joints). Pure: no
// state is kept between calls (each call analyses the KKT pattern again; a sink keeps one).
std::vector<JointReaction> joint_reactions(const Model& model, const Effects& effects, const std::vector<int>& redundant_rows,
                                           const std::vector<int>& joints, double t, const VecX& q, const VecX& v,
                                           const VecX& z, LinearSolverKind linear = LinearSolverKind::Augmented);

// The joints named by outputs.reactions (all: every moving tree joint and loop with constraint
// rows, in model order — floating joints have none; named explicitly, they report zeros).
// Throws InputError at `outputs` for a name that is not a moving joint or loop of the model.
std::vector<int> reaction_joints(const Model& model, const OutputSettings& outputs);

class ReactionsCsv : public OutputSink {
 public:
  // The joints of sim.scene().outputs.reactions; throws InputError (at outputs) for unknown names.
  ReactionsCsv(Simulation& sim, const std::string& csv_path);
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;
  void flush() override {
    if (csv_) csv_->flush();
  }
  void close() override {
    if (csv_) csv_->close();
  }

  // The reactions of joints() at (t, q, v, z), and the same as one CSV row (t first).
  std::vector<JointReaction> evaluate(double t, const VecX& q, const VecX& v, const VecX& z);
  std::vector<double> row(double t, const VecX& q, const VecX& v, const VecX& z);
  const std::vector<int>& joints() const { return joints_; }
  std::vector<std::string> columns() const;

 private:
  Simulation& sim_;
  const Model& model_;
  std::vector<int> joints_;
  Dynamics dynamics_;
  std::vector<int> redundant_;       // the rows switched off in dynamics_ (refreshed from sim_)
  bool synced_ = false;
  VecX vdot_, lambda_;
  std::unique_ptr<CsvFile> csv_;
  void sync_redundant_rows();
};

}  // namespace loopsim
