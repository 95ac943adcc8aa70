// The tyre effect (`tires`): every <tire> of the model on a flat road, with the force law the
// scene chooses (tire_models.hpp). No spin coordinate: the wheel is part of its knuckle or carrier
// and rolls freely, so the slips come from the velocity of the knuckle's material point at the
// contact (κ = 0), as vehicle-data §8 prescribes for wheels fixed to their knuckles.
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
// speed controller puts on this tyre. The force F = F_x e_x + F_y e_y + F_z n acts at P, M_z
// about n, all by virtual work on the wheel's body.
#pragma once

#include <string>
#include <vector>

#include "dynamics/tire_models.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"

namespace loopsim {

struct TireUnit {
  TireParams params;
  double vertical_stiffness = 0.0;    // N/m
  double vertical_damping = 0.0;      // N·s/m
  double rolling_resistance = 0.0;    // coefficient f_r
};

struct TireSet {
  TireModel law = TireModel::Fiala;
  double road_height = 0.0;
  std::vector<TireUnit> units;        // per Model::tires
};

// Reads the parameter groups of every tyre for the chosen law; throws InputError at the tyre's
// line for a missing or impossible parameter (the law needs what it needs, nothing more).
TireSet make_tire_set(const Model& model, const TireSettings& settings);

// One tyre's contact state and forces (ISO wheel axes at the contact point).
struct TireContact {
  bool in_contact = false;
  Vec3 point = Vec3::Zero(), e_x = Vec3::UnitX(), e_y = Vec3::UnitY(), n = Vec3::UnitZ();
  double deflection = 0.0;           // δ (m)
  double fz = 0.0, alpha = 0.0;      // N, rad
  double vx = 0.0;                   // m/s along the heading
  TireForce force;                   // fx includes rolling resistance and drive
};

// drive: longitudinal force (N) added at this tyre (speed control).
TireContact tire_contact(const Model& model, const TireSet& set, int k, const VecX& q, const VecX& v, double drive);
// drive: the longitudinal force on each tyre whose entry in `driven` is set (driven empty: none).
void add_tire_forces(const Model& model, const TireSet& set, const VecX& q, const VecX& v, double drive,
                     const std::vector<char>& driven, VecX& Q);
// ½ k_z δ² summed: the energy stored in the tyres' vertical springs. It is the potential of the
// vertical force for translations only: the force acts at the contact point P, whose lever arm
// about the centre is R − δ/|d_z| rather than R, so under rotations the two differ by O(δ/R). The
// tyres never enter an energy-conservation check (their slip forces do work anyway); this term
// only completes the mechanical energy that runs report.
double tire_potential(const Model& model, const TireSet& set, const VecX& q);

}  // namespace loopsim
