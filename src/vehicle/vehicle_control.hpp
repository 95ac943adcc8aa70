// Scene-side effects of a vehicle run (DESIGN.md §5): the steering driver, the speed controller
// and aerodynamic drag. Each is built from the scene only when the scene names it.
//
//  * steering: the handwheel profile δ_H(t) (a table, linear between rows) drives the model's
//    <driver> on the rack (its DriverProfile, dynamics/driver_profile.hpp): f(t) = δ_H(t) / ratio / g, g the linkage gain (mean road-wheel angle
//    per rack travel), ḟ its slope, f̈ = 0 between rows. A corner of the table is a jump of ḟ: the
//    velocity projection (Eq. 21) applies it as the mass-weighted impulse it is.
//  * speed_control: u = forward speed of the chassis COM along its heading (chassis x projected
//    on the road, unit), e = u_ref − u, F = m_total (k_p e + k_i z) with ż = e (one auxiliary
//    state), along the heading at the driven tyres (split evenly) or at the chassis COM.
//  * aero: F = −½ ρ c_dA |V| V at the chassis COM.
#pragma once

#include <vector>

#include "dynamics/chassis.hpp"
#include "dynamics/constraints.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"

namespace loopsim {

struct SpeedController {
  ChassisRef chassis;
  double speed = 0.0, kp = 0.0, ki = 0.0, total_mass = 0.0;
  std::vector<int> driven;           // indices into Model::tires; empty: at the chassis COM
  std::vector<char> driven_mask;     // per Model::tires: takes a share of the force (empty without driven tyres)
  double force(const VecX& q, const VecX& v, double z) const;  // N along the heading
  double error(const VecX& q, const VecX& v) const;            // ż
};

struct AeroDrag {
  ChassisRef chassis;
  double coefficient = 0.0;          // ½ ρ c_dA (kg/m)
};

struct Effects;
// The speed controller's force on each of its driven tyres (its share), and the drive on tyre
// `tire` (that share if it is driven, else 0; 0 without speed control or tyres).
double drive_per_driven_tire(const SpeedController& c, const VecX& q, const VecX& v, const VecX& z);
double tire_drive_force(const Effects& effects, int tire, const VecX& q, const VecX& v, const VecX& z);

}  // namespace loopsim
