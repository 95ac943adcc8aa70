// Effects: the forces a scene asks for, resolved against the model once (DESIGN.md §5). An effect
// the scene does not name is not in this record at all: its part stays empty and its element
// (force_element.hpp) is skipped after one test. The fields are each element's resolved part.
//
// Equations of motion in the Cartesian coordinates (README "Conventions"), per body
//   m ṙ̇ = f,     J' ω̇' + ω' × J' ω' = n',
// so Q = [f (world); n' − ω' × J'ω' (body axes)] and M = diag(m I₃, J') is constant. Every force
// element contributes through virtual work, Q += gᵀ·F with g the gradient (w.r.t. the increments
// (δr, δθ)) of the scalar its force acts along: a joint coordinate for efforts and joint damping,
// the spring length ℓ for spring-dampers (with F = −tension).
#pragma once

#include <any>
#include <optional>
#include <string>
#include <vector>

#include "common/boxed.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/driver_profile.hpp"
#include "model/model.hpp"
#include "model/scene.hpp"

namespace loopsim {

// The vehicle elements' parts (vehicle/tires.hpp, vehicle/vehicle_control.hpp): declared here and
// held boxed, so that dynamics/ does not include vehicle/, which builds on it.
struct TireSet;
struct SpeedController;
struct AeroDrag;

class ForceElement;

struct JointLoad {
  int joint = -1;                                   // index in Model::joints
  double effort = 0.0;                              // constant, when table is empty
  std::vector<std::pair<double, double>> table;     // (t, effort), t increasing
  double at(double t) const;                        // linear interpolation, held outside the table
};

struct Effects {
  bool gravity = false;
  Vec3 g = Vec3::Zero();
  bool springs = false;          // stiffness of the model's spring-dampers
  bool dampers = false;          // damping of the model's spring-dampers
  bool joint_damping = false;    // <dynamics damping> of joints
  bool bumpstops = false;        // the model's <bump_stop>s
  bool antiroll = false;         // the model's <antiroll_bar>s
  std::vector<double> antiroll_offsets;  // h_L − h_R of each bar at the zero pose (its unloaded state)
  std::vector<JointLoad> loads;  // scene loads act whenever listed
  std::vector<int> damped_joints;
  Boxed<TireSet> tires;          // tires
  bool steering = false;         // steering (drives the rack's <driver>)
  std::vector<DriverProfile> drivers;  // per Model::drivers (held at zero unless steered)
  Boxed<SpeedController> speed_control;  // speed_control: one auxiliary state (∫e dt)
  Boxed<AeroDrag> aero;          // aero
  // The parts of elements that have no field here (those that read their own model element,
  // model/model_element.hpp): what make() resolved, by element. An element is made when it has one.
  std::vector<std::pair<const ForceElement*, std::any>> parts;
  const std::any* part(const ForceElement* element) const;

  // Auxiliary states integrated beside (q, v): the speed controller's integral (z(0) when there
  // is one), then the tyres' relaxed slip angles (TireUnit::relaxation_state). The sum over the
  // active force elements (force_element.hpp).
  int aux_size() const;
  // Energy is conserved when only gravity and (spring, bump-stop, anti-roll) springs act: when
  // every active force element is conservative.
  bool conservative() const;
};

// Each registered element the scene lists resolved into the record, in the table's order
// (force_element_table(); its rows without a name, the scene loads and the drivers' motion, always).
// Throws InputError at the scene line for a load on an unknown joint or one without a coordinate,
// and for an effect named without what it needs (steering without a `steering` block, ...).
Effects make_effects(const Model& model, const Scene& scene);

// The drivers' motion at t into ws (before evaluating Φ, Φ_q v = ν or γ at t).
// With left_limit, at an input corner the motion leading up to it (DriverProfile::at).
void set_driver_motion(const Effects& effects, double t, ConstraintWorkspace& ws, bool left_limit = false);

// Q (6·nb) at (t, q, v, z) (z: the auxiliary states, aux_size()): gyroscopic terms always, then
// the active effects.
void generalized_forces(const Model& model, const Effects& effects, double t, const VecX& q, const VecX& v, const VecX& z,
                        VecX& Q);
// The times where an input table has a corner (steering and load table rows), ascending: the
// step loop lands on each, so that a jump of a driver's rate or of a load's slope happens there
// and not somewhere inside a step.
std::vector<double> time_breakpoints(const Effects& effects);
// ż of the auxiliary states at (q, v, z).
void aux_derivative(const Effects& effects, const VecX& q, const VecX& v, const VecX& z, VecX& zdot);
double kinetic_energy(const Model& model, const VecX& v);
// Gravity, spring, bump-stop, anti-roll and tyre-spring potential of the active effects (zero of
// gravity at the world origin).
double potential_energy(const Model& model, const Effects& effects, const VecX& q);

}  // namespace loopsim
