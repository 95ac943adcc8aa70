#include "dynamics/body_points.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "dynamics/force_elements.hpp"

namespace loopsim {

void add_spring_damper_forces(const Model& model, bool springs, bool dampers, const VecX& q, const VecX& v, VecX& Q) {
  for (const SpringDamper& sd : model.spring_dampers) {
    const PointState a = point_state(q, v, sd.body_i, sd.s_i), c = point_state(q, v, sd.body_j, sd.s_j);
    const Vec3 d = c.p - a.p;
    const double len = d.norm();
    if (len < 1e-12) continue;  // coincident points: the direction is undefined, so is the force
    const Vec3 u = d / len;
    double tension = 0.0;
    if (springs) tension += sd.spring_law.empty() ? sd.stiffness * (len - sd.free_length) : sd.spring_law.value(len - sd.free_length);
    if (dampers) {
      const double rate = u.dot(c.v - a.v);
      tension += sd.damper_law.empty() ? sd.damping * rate / (1.0 + sd.degressivity * std::abs(rate)) : sd.damper_law.value(rate);
    }
    // ℓ = |d|, ∂ℓ/∂x = uᵀ (J_c − J_a): a tension pulls the points together (force −tension along ℓ).
    add_body(Q, sd.body_i, -u.transpose() * a.J, -tension);
    add_body(Q, sd.body_j, u.transpose() * c.J, -tension);
  }
}

double spring_potential(const Model& model, const VecX& q) {
  double V = 0.0;
  for (const SpringDamper& sd : model.spring_dampers) {
    const double len = (point_state(q, {}, sd.body_j, sd.s_j).p - point_state(q, {}, sd.body_i, sd.s_i).p).norm();
    const double e = len - sd.free_length;
    V += sd.spring_law.empty() ? 0.5 * sd.stiffness * e * e : sd.spring_law.integral(e);
  }
  return V;
}

namespace {
// The model's spring-dampers, one element answering to two effect names: `springs` (their
// stiffness) and `dampers` (their damping), summed into one tension per spring-damper.
class SpringDampers final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model& model) const override { return !model.spring_dampers.empty(); }
  void make(std::string_view name, const Model&, const Scene&, Effects& e) const override {
    (name == "springs" ? e.springs : e.dampers) = true;
  }
  bool active(const Effects& e) const override { return e.springs || e.dampers; }
  void add_forces(const Model& model, const Effects& e, double, const VecX& q, const VecX& v, const VecX&, VecX& Q) const override {
    add_spring_damper_forces(model, e.springs, e.dampers, q, v, Q);
  }
  bool conservative(const Effects& e) const override { return !e.dampers; }
  void make_static(Effects& e) const override { e.dampers = false; }
  double potential(const Model& model, const Effects& e, const VecX& q) const override { return e.springs ? spring_potential(model, q) : 0.0; }
};
}  // namespace

const ForceElement& spring_damper_element() {
  static const SpringDampers element;
  return element;
}

}  // namespace loopsim
