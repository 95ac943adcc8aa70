#include "dynamics/body_points.hpp"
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

}  // namespace loopsim
