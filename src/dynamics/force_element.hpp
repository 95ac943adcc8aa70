// Force elements behind one interface (DESIGN.md §5). A ForceElement is one kind of force the
// scene can name in `effects` (gravity, springs and dampers, joint damping, anti-roll bars, bump
// stops, tyres, steering, speed control, aero) or that is made whatever the scene lists (its
// `loads`; the drivers' motion, which adds no force but has time breakpoints). The kinds are registered in one table, force_element_table() in
// force_element_table.cpp: effect name → element, in the order the scene reader lists the names.
// make_effects, generalized_forces, potential_energy, aux_size/aux_derivative, time_breakpoints,
// Effects::conservative() and the reader's known_effects() all iterate that table; none of them
// names an element.
//
// An element kind is stateless: what it resolved from the model and the scene (a flag, the tyre
// set, the bars' zero-pose offsets ...) lives in its part of Effects, the one record a run, the
// K&C rig, the static equilibrium and the tests read and set. make() is called only for the names
// the scene lists (all those the model defines when it omits `effects`) and for the rows without a
// name; an element the scene does not list leaves its part of Effects empty, is not active(), and
// costs one test per evaluation.
//
// Order. Each row has the place where the element adds into Q (and into V): the order of the
// chain of ifs this table replaced, so that every floating-point sum rounds as before. The
// gyroscopic terms come first (always), then gravity, the spring-dampers, bump stops, anti-roll
// bars, tyres, speed control, aero, the scene loads and last joint damping. make() runs in table
// order, so an element may read what an earlier row resolved (speed control reads the tyres).
// Auxiliary states: the speed controller's integral is z(0), the tyres' relaxed slip angles are the
// last entries of z; each element writes its own entries of ż.
//
// Adding a force element (say <rotary_damper>): one file, dynamics/rotary_dampers.cpp (or in the
// folder it belongs to), and one row of force_element_table.cpp — joint_springs.cpp is the model.
// Its class derives from ForceElement (listed_by_default if the model's elements should act when
// the scene omits `effects`, make, active, add_forces, conservative and potential, make_static if
// it needs motion) and, when it reads an element of the model file, from ModelElementKind
// (model/model_element.hpp: the tag, its attributes, read, resolve, the numbers model_overrides
// may set). make() records its part in Effects::parts (std::any); active() looks it up there; the
// Model's records of its kind are model.elements_of(*this). Add a function returning its one
// instance (and its kind), the row {"rotary_dampers", &rotary_damper_element(), order,
// &rotary_damper_kind()} with the functions' declarations, and the .cpp's line in
// src/CMakeLists.txt. The URDF reader then reads and checks <rotary_damper>, the builder resolves
// it, the scene reader knows the effect and the overrides, the check report counts it, and the
// energy check knows whether it conserves.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "model/model.hpp"
#include "model/model_element.hpp"
#include "model/scene.hpp"

namespace loopsim {

struct Effects;

class ForceElement {
 public:
  virtual ~ForceElement() = default;

  // Listed when the scene omits `effects`: what the model defines (its springs, its tyres ...).
  // Scene-side effects need their settings and are named explicitly (false).
  virtual bool listed_by_default(std::string_view name, const Model& model) const = 0;
  // The scene lists `name`: resolve it against the model into e. Throws InputError at the scene
  // line for an effect named without what it needs.
  virtual void make(std::string_view name, const Model& model, const Scene& scene, Effects& e) const = 0;
  // e holds this element (made, or set by hand). The calls below are made only then.
  virtual bool active(const Effects& e) const = 0;

  virtual void add_forces(const Model& model, const Effects& e, double t, const VecX& q, const VecX& v, const VecX& z,
                          VecX& Q) const = 0;
  // Its forces are −∇potential (or none): the energy balance holds while only such elements act.
  virtual bool conservative(const Effects& e) const = 0;
  virtual double potential(const Model&, const Effects&, const VecX&) const { return 0.0; }

  virtual int aux_size(const Effects&) const { return 0; }
  virtual void aux_derivative(const Effects&, const VecX& /*q*/, const VecX& /*v*/, const VecX& /*z*/, VecX& /*zdot*/) const {}
  // Times where an input table of the element has a corner (appended; sorted by the caller).
  virtual void add_time_breakpoints(const Effects&, std::vector<double>& /*t*/) const {}
  // For the static equilibrium (static_effects): switch off in e what needs motion or time (a
  // damping, a controller, a load); what acts at rest (a spring, gravity) stays, the default.
  virtual void make_static(Effects&) const {}
  // Joints whose coordinate no force at rest depends on (a wheel's spin): the static equilibrium
  // holds them where they are (appended).
  virtual void add_neutral_joints(const Model&, const Effects&, std::vector<int>& /*joints*/) const {}

  // The start of a run (Simulation::initial_state), after the joints' initial velocities, in table
  // order: what the element adds to v (rolling wheels start rolling at the scene's initial
  // velocity), then the start of its auxiliary states in z (zero unless it says otherwise).
  virtual void start_velocities(const Model&, const Effects&, const Scene&, const VecX& /*q*/, VecX& /*v*/) const {}
  virtual void start_aux(const Model&, const Effects&, const VecX& /*q*/, const VecX& /*v*/, VecX& /*z*/) const {}
};

struct ForceElementEntry {
  std::string_view name;         // the scene's effect name; empty: acts whenever Effects holds it (scene loads)
  const ForceElement* element;   // one element may answer to two names (springs, dampers)
  int order;                     // where it adds into Q and V, ascending
  // The model file's element it reads (model/model_element.hpp), for elements that read their own;
  // null for the built-in ones (their spec, Model record, builder step and reader entry are
  // written out) and for scene-side effects.
  const ModelElementKind* model_element = nullptr;
};

// Every registered element, in the order the scene reader lists the names (known_effects()).
std::span<const ForceElementEntry> force_element_table();
// The model elements' kinds of the table, and the one reading URDF element `tag` (null: none).
std::vector<const ModelElementKind*> model_element_kinds();
const ModelElementKind* find_model_element_kind(std::string_view tag);
// The distinct elements by `order`: the order of generalized_forces, potential_energy, aux_derivative.
std::span<const ForceElement* const> force_elements_in_order();

}  // namespace loopsim
