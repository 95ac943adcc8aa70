#include <cmath>

#include "dynamics/body_points.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "dynamics/force_elements.hpp"

namespace loopsim {

namespace {
// ℓ − ℓ_max above the range, ℓ − ℓ_min below it, 0 inside.
double excess(const BumpStop& b, double len) {
  if (len > b.max_length) return len - b.max_length;
  if (len < b.min_length) return len - b.min_length;
  return 0.0;
}

// The tension (> 0 pulls the points together) at an excess e ≠ 0, and the energy stored: the
// end's law of the penetration |e|, or k·e.
double tension(const BumpStop& b, double e) {
  const Curve& law = e > 0.0 ? b.extension_law : b.compression_law;
  if (law.empty()) return b.stiffness * e;
  return e > 0.0 ? law.value(e) : -law.value(-e);
}
double energy(const BumpStop& b, double e) {
  const Curve& law = e > 0.0 ? b.extension_law : b.compression_law;
  if (law.empty()) return 0.5 * b.stiffness * e * e;
  return law.integral(std::abs(e));
}
}  // namespace

void add_bump_stop_forces(const Model& model, const VecX& q, VecX& Q) {
  for (const BumpStop& b : model.bump_stops) {
    const PointState a = point_state(q, {}, b.body_i, b.s_i), c = point_state(q, {}, b.body_j, b.s_j);
    const Vec3 d = c.p - a.p;
    const double len = d.norm();
    const double e = excess(b, len);
    if (e == 0.0 || len < 1e-12) continue;
    const Vec3 u = d / len;
    const double T = tension(b, e);
    add_body(Q, b.body_i, -u.transpose() * a.J, -T);
    add_body(Q, b.body_j, u.transpose() * c.J, -T);
  }
}

double bump_stop_potential(const Model& model, const VecX& q) {
  double V = 0.0;
  for (const BumpStop& b : model.bump_stops) {
    const double e = excess(b, (point_state(q, {}, b.body_j, b.s_j).p - point_state(q, {}, b.body_i, b.s_i).p).norm());
    if (e != 0.0) V += energy(b, e);
  }
  return V;
}

namespace {
// The model's <bump_stop>s (`bumpstops`).
class BumpStops final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model& model) const override { return !model.bump_stops.empty(); }
  void make(std::string_view, const Model&, const Scene&, Effects& e) const override { e.bumpstops = true; }
  bool active(const Effects& e) const override { return e.bumpstops; }
  void add_forces(const Model& model, const Effects&, double, const VecX& q, const VecX&, const VecX&, VecX& Q) const override {
    add_bump_stop_forces(model, q, Q);
  }
  bool conservative(const Effects&) const override { return true; }
  double potential(const Model& model, const Effects&, const VecX& q) const override { return bump_stop_potential(model, q); }
};
}  // namespace

const ForceElement& bump_stop_element() {
  static const BumpStops element;
  return element;
}

}  // namespace loopsim
