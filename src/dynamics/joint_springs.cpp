// <joint_spring>: a spring-damper along one joint's coordinate, the model element a torsion bar,
// a return spring on a hinge or a spring-loaded slider is (MuJoCo's joint stiffness/springref,
// Gazebo's springStiffness/springReference). In the model file, beside the joints:
//
//   <joint_spring name="hinge_return" joint="hinge" stiffness="12.5" damping="0.3" reference="0.2"/>
//
// on a moving tree joint or loop with one coordinate q (a revolute angle in rad, a prismatic
// translation in m): the generalized force −k (q − q_ref) − c q̇ along q (N·m or N, through the
// coordinate's gradient on both bodies, as joint efforts act), potential ½ k (q − q_ref)².
// stiffness ≥ 0 (N·m/rad or N/m), damping ≥ 0 (N·m·s/rad or N·s/m), reference q_ref (rad or m, 0 by
// default). Effect name `joint_springs`, listed when the scene omits `effects` and the model has
// one; conservative while no spring has damping. A revolute deflection is taken within ±π of
// q_ref: Cartesian coordinates hold the relative rotation, not the turns, so a hinge turned past
// half a revolution from its rest angle is pulled on round (the potential is continuous there,
// the torque turns over).
//
// This file is the whole element: its model element kind (reading, resolving, the numbers
// model_overrides may set) and its force element; its one row is in force_element_table.cpp.
#include <algorithm>
#include <limits>

#include "dynamics/body_points.hpp"
#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"

namespace loopsim {

namespace {

struct JointSpringSpec {
  std::string joint;
  double stiffness = 0.0, damping = 0.0, reference = 0.0;
};

struct JointSpring {
  int joint = -1;  // in Model::joints
  double stiffness = 0.0, damping = 0.0, reference = 0.0;
};

// The element's part of Effects: whether a spring has damping (then the energy is not conserved).
struct Made {
  bool damped = false;
};

class JointSprings final : public ForceElement, public ModelElementKind {
 public:
  // ----- the model element ----------------------------------------------------------------------
  std::string_view tag() const override { return "joint_spring"; }
  std::string_view label() const override { return "joint springs"; }
  ElementShape shape() const override { return {{"joint", "stiffness", "damping", "reference"}, {}}; }
  std::any read(const ElementSource& e) const override {
    JointSpringSpec s;
    s.joint = e.text("joint");
    s.stiffness = e.number_or("stiffness", 0.0);
    s.damping = e.number_or("damping", 0.0);
    s.reference = e.number_or("reference", 0.0);
    if (!e.has("stiffness") && !e.has("damping"))
      throw InputError(e.where(), "<joint_spring> '" + e.text("name") + "' needs a 'stiffness' or a 'damping' attribute");
    return s;
  }
  std::any resolve(const Model& model, const ModelElementSpec& spec) const override {
    const JointSpringSpec& s = spec.as<JointSpringSpec>();
    const std::string what = "joint_spring '" + spec.name + "'";
    if (!(s.stiffness >= 0.0) || !(s.damping >= 0.0))
      throw InputError(spec.where, what + " needs a non-negative stiffness and damping");
    JointSpring out;
    out.joint = resolve_coordinate_joint(model, s.joint, spec.where, what);
    out.stiffness = s.stiffness;
    out.damping = s.damping;
    out.reference = s.reference;
    return out;
  }
  std::vector<ElementNumber> numbers() const override {
    return {{"stiffness", 1, true}, {"damping", 1, true}, {"reference", 1, false}};
  }
  double* number_in(std::any& spec, std::string_view attribute) const override {
    JointSpringSpec& s = std::any_cast<JointSpringSpec&>(spec);
    if (attribute == "stiffness") return &s.stiffness;
    if (attribute == "damping") return &s.damping;
    if (attribute == "reference") return &s.reference;
    return nullptr;
  }

  // ----- the force element ----------------------------------------------------------------------
  bool listed_by_default(std::string_view, const Model& model) const override { return !model.elements_of(*this).empty(); }
  void make(std::string_view, const Model& model, const Scene& scene, Effects& e) const override {
    if (model.elements_of(*this).empty())
      throw InputError(scene.effects_where, "effect 'joint_springs' is named but " + model.file + " has no <joint_spring>");
    Made made;
    for (const ModelElement* el : model.elements_of(*this)) made.damped = made.damped || el->as<JointSpring>().damping != 0.0;
    e.parts.emplace_back(this, made);
  }
  bool active(const Effects& e) const override { return e.part(this) != nullptr; }
  void add_forces(const Model& model, const Effects&, double, const VecX& q, const VecX& v, const VecX&, VecX& Q) const override {
    Row6 gp, gs;
    for (const ModelElement* el : model.elements_of(*this)) {
      const JointSpring& s = el->as<JointSpring>();
      const double x = joint_coordinate(model, s.joint, q, s.reference, &gp, &gs) - s.reference;
      const double rate = s.damping != 0.0 ? joint_coordinate_rates(model, s.joint, q, v, s.reference).rate : 0.0;
      const double F = -s.stiffness * x - s.damping * rate;
      add_body(Q, model.joints[s.joint].body_p, gp, F);
      add_body(Q, model.joints[s.joint].body_s, gs, F);
    }
  }
  bool conservative(const Effects& e) const override { return !std::any_cast<const Made&>(*e.part(this)).damped; }
  double potential(const Model& model, const Effects&, const VecX& q) const override {
    double V = 0.0;
    for (const ModelElement* el : model.elements_of(*this)) {
      const JointSpring& s = el->as<JointSpring>();
      const double x = joint_coordinate(model, s.joint, q, s.reference) - s.reference;
      V += 0.5 * s.stiffness * x * x;
    }
    return V;
  }
};

}  // namespace

const ForceElement& joint_spring_element() {
  static const JointSprings element;
  return element;
}
const ModelElementKind& joint_spring_kind() {
  return static_cast<const JointSprings&>(joint_spring_element());
}

}  // namespace loopsim
