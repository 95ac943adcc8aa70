// The tyre effect (`tires`): every <tire> of the model on a flat road, with the force law the
// scene chooses (tire_models.hpp). Two kinds of wheel:
//  * welded: the tyre's body is its knuckle or carrier (a fixed wheel joint merged it); the wheel
//    rolls freely by assumption, so κ = 0 and the slips come from the velocity of the knuckle's
//    material point at the contact, as vehicle-data §8 prescribes for wheels fixed to knuckles;
//  * spinning: the tyre's body is joined to its carrier by a revolute joint whose axis is the
//    tyre's spin axis. Then κ = −V_sx / max(|V_x|, v_min), V_sx the wheel's material contact-point
//    velocity along e_x (= V_x − Ω r, r = |P − C| the loaded radius taken as the rolling radius
//    [A]) and V_x that of the carrier's point at P (the wheel's velocity without its spin
//    relative to the carrier). The
//    speed controller's drive on a driven spinning wheel is a torque T = F·R (R the unloaded
//    radius) between carrier and wheel instead of a force at P; the brake torque of the scene
//    (TireSettings) acts the same way against the wheel's spin relative to its carrier,
//    T_b·tanh(Ω_rel/ω_b), ω_b = 0.5 rad/s (a smooth Coulomb sign; Ω at 80 km/h is ≈ 70 rad/s).
// First-order lateral relaxation (UA with a relaxation length σ > 0): one auxiliary state α′ per
// tyre, σ α̇′ = |V_x| (α − α′), the law evaluated at α′ instead of α (ADAMS/RecurDyn's form).
// Out of contact α̇′ = 0. The relaxation states are the last entries of z (after the speed
// controller's integral, which the static equilibrium drops).
//
// Geometry per tyre, in the world (road plane z = road_height, normal n = +z):
//   C = r + A c (wheel centre),  a = A a' (unit spin axis, pointing to the vehicle's left),
//   d = −(n − (n·a) a)/|n − (n·a) a|  (the disc's downward radius, in the wheel plane),
//   h = C_z − road_height,  penetration δ = R |d_z| − h,  contact point P = C + d h/|d_z|,
//   heading e_x = (a × n)/|a × n|,  lateral e_y = n × e_x (left).
// Slips at P of the knuckle: V = ṙ + ω × (P − r), V_x = V·e_x, V_y = V·e_y,
//   α = atan(V_y / max(|V_x|, v_min))    (ISO: F_y = −C_α α for small α; v_min = 0.1 m/s keeps it finite at rest).
// Vertical force F_z = max(0, k_z δ + c_z δ̇) with δ̇ = −Ċ·n, zero when δ ≤ 0 (no tension).
// Longitudinal force: rolling resistance −f_r F_z·tanh(V_x / v_min) plus any drive force the
// speed controller puts on this tyre (welded wheel); on a spinning wheel F_x is the law's at κ and
// the rolling resistance is the moment of that force at the loaded radius, on the wheel about its
// spin axis (the road's; a free-rolling wheel then takes κ < 0 and passes −f_r F_z to its axle). The force F = F_x e_x + F_y e_y + F_z n acts at P, M_z
// about n, all by virtual work on the wheel's body.
#pragma once

#include <string>
#include <vector>

#include "model/model.hpp"
#include "model/scene.hpp"
#include "vehicle/tire_models.hpp"

namespace loopsim {

struct TireUnit {
  TireParams params;
  double vertical_stiffness = 0.0;    // N/m
  double vertical_damping = 0.0;      // N·s/m
  double rolling_resistance = 0.0;    // coefficient f_r
  int carrier = kGround;              // spinning wheel: the body its spin joint joins it to (kGround: welded)
  int spin_joint = -1;                // spinning wheel: that joint (index into Model::joints)
  double brake_share = 0.0;           // fraction of the scene's brake torque on this wheel
  int relaxation_state = -1;          // α′ is z(z.size() − relaxation_states + this) (−1: no relaxation)
  bool spins() const { return carrier != kGround; }
};

struct TireSet {
  TireModel law = TireModel::Fiala;
  double road_height = 0.0;
  std::vector<Tire> geometry;         // copy of Model::tires (the aux derivative has no model)
  std::vector<TireUnit> units;        // per Model::tires
  std::vector<std::pair<double, double>> brake_torque;  // total (t, N m); empty: no brakes
  int relaxation_states = 0;          // number of α′ states
  double brake_at(double t) const;    // total brake torque at t
};

// Reads the parameter groups of every tyre for the chosen law; throws InputError at the tyre's
// line for a missing or impossible parameter (the law needs what it needs, nothing more), and at
// the scene's tires block for brakes without a spinning wheel.
TireSet make_tire_set(const Model& model, const TireSettings& settings);

// One tyre's contact state and forces (ISO wheel axes at the contact point).
struct TireContact {
  bool in_contact = false;
  Vec3 point = Vec3::Zero(), e_x = Vec3::UnitX(), e_y = Vec3::UnitY(), n = Vec3::UnitZ();
  double deflection = 0.0;           // δ (m)
  double fz = 0.0, alpha = 0.0;      // N, rad (α: the kinematic slip angle)
  double alpha_law = 0.0;            // rad: the slip angle the law was evaluated at (α′ when relaxed)
  double kappa = 0.0;                // longitudinal slip (0 on a welded wheel)
  double vx = 0.0;                   // m/s along the heading
  double rolling_resistance = 0.0;   // −f_r F_z tanh(V_x/v_min) (N): in fx on a welded wheel
  double rolling_moment = 0.0;       // spinning wheel: rolling_resistance·|P − C| about the spin axis (N m)
  TireForce force;                   // fx: on a welded wheel with rolling resistance and drive; on a spinning one the law's
};

// drive: longitudinal force (N) the speed controller puts on this tyre: added to F_x on a welded
// wheel; on a spinning wheel it becomes the torque drive·R (add_tire_forces), F_x is the law's.
// z: the auxiliary states (the relaxed slip angles are its last relaxation_states entries); null or
// shorter: the law takes the kinematic α.
TireContact tire_contact(const Model& model, const TireSet& set, int k, const VecX& q, const VecX& v, double drive,
                         const VecX* z = nullptr);
// drive: the longitudinal force on each tyre whose entry in `driven` is set (driven empty: none);
// t: for the brake torque table.
void add_tire_forces(const Model& model, const TireSet& set, double t, const VecX& q, const VecX& v, const VecX& z,
                     double drive, const std::vector<char>& driven, VecX& Q);
// α̇′ of the relaxation states into the last relaxation_states entries of zdot (sized as z).
void tire_relaxation_derivative(const TireSet& set, const VecX& q, const VecX& v, const VecX& z, VecX& zdot);
// The wheel's spin rate relative to its carrier about the tyre axis (rad/s; 0 for a welded wheel).
double relative_spin_rate(const TireSet& set, int k, const VecX& q, const VecX& v);
// ½ k_z δ² summed: the energy stored in the tyres' vertical springs. It is the potential of the
// vertical force for translations only: the force acts at the contact point P, whose lever arm
// about the centre is R − δ/|d_z| rather than R, so under rotations the two differ by O(δ/R). The
// tyres never enter an energy-conservation check (their slip forces do work anyway); this term
// only completes the mechanical energy that runs report.
double tire_potential(const Model& model, const TireSet& set, const VecX& q);

}  // namespace loopsim
