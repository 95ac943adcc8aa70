// The prescribed motion of the model's <driver> rows (DESIGN.md §3): f(t) for each row
// q(joint) − f(t) = 0. Drivers are a mechanism's (a crank turned at a rate, a rack moved by a
// table); the vehicle's steering writes its handwheel profile into the rack's (vehicle_control.hpp).
#pragma once

#include <string>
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

// Per Model::drivers: the scene's `drivers` for the ones they name, zero (held) for the others.
// Throws InputError at the scene's entry for an unknown driver name.
std::vector<DriverProfile> make_driver_profiles(const Model& model, const Scene& scene);

// The model's <driver> names, comma-separated ("none" without any), for messages.
std::string driver_names(const Model& model);

}  // namespace loopsim
