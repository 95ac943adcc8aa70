// Scene-side effects of a vehicle run (DESIGN.md §5): the steering driver, the speed controller
// and aerodynamic drag. Each is built from the scene only when the scene names it.
//
//  * steering: the handwheel profile δ_H(t) (a table, linear between rows) drives the model's
//    <driver> on the rack: f(t) = δ_H(t) / ratio / g, g the linkage gain (mean road-wheel angle
//    per rack travel), ḟ its slope, f̈ = 0 between rows. A corner of the table is a jump of ḟ: the
//    velocity projection (Eq. 21) applies it as the mass-weighted impulse it is.
//  * speed_control: u = forward speed of the chassis COM along its heading (chassis x projected
//    on the road, unit), e = u_ref − u, F = m_total (k_p e + k_i z) with ż = e (one auxiliary
//    state), along the heading at the driven tyres (split evenly) or at the chassis COM.
//  * aero: F = −½ ρ c_dA |V| V at the chassis COM.
#pragma once

#include <vector>

#include "dynamics/constraints.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"

namespace loopsim {

// The prescribed motion of one driver (scene.hpp, DriverSettings): a table of (t, joint
// coordinate), linear between rows, or a half-cosine ramp, or a sine.
struct DriverProfile {
  DriverSettings::Kind kind = DriverSettings::Kind::Table;
  std::vector<std::pair<double, double>> table;  // empty table: held at zero
  DriverSettings shape;                          // ramp and sine parameters
  // Set between steps (Simulation::set_driver): value + rate·(t − t0), replacing the profile.
  bool input = false;
  double input_t0 = 0.0, input_value = 0.0, input_rate = 0.0;
  // At a corner the motion that follows it (right-continuous); with left_limit the one that
  // leads up to it (for the stages of a step that ends there).
  DriverMotion at(double t, bool left_limit = false) const;
  std::vector<double> corners() const;           // where ḟ or f̈ jumps
};

// Per Model::drivers: the steering profile for the driver it names, the scene's `drivers` for
// the ones they name, zero (held) for the others. Throws InputError for an unknown driver name or
// a driver given twice.
std::vector<DriverProfile> make_driver_profiles(const Model& model, const Scene& scene, bool steering);

struct ChassisRef {
  int body = kGround;
  Transform X_BC;                    // chassis link frame in its body's frame
};
// The scene's vehicle.chassis; throws InputError at `needed_by` when it is missing or unknown.
ChassisRef make_chassis_ref(const Model& model, const Scene& scene, const SourceLocation& needed_by, const std::string& what);

// Unit heading (chassis x projected on the road plane) and the forward speed of the chassis COM.
Vec3 chassis_heading(const ChassisRef& c, const VecX& q);
double chassis_forward_speed(const ChassisRef& c, const VecX& q, const VecX& v);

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

}  // namespace loopsim
