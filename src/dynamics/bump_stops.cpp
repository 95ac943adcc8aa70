#include "dynamics/body_points.hpp"
#include "dynamics/force_elements.hpp"

namespace loopsim {

namespace {
// ℓ − ℓ_max above the range, ℓ − ℓ_min below it, 0 inside.
double excess(const BumpStop& b, double len) {
  if (len > b.max_length) return len - b.max_length;
  if (len < b.min_length) return len - b.min_length;
  return 0.0;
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
    const double tension = b.stiffness * e;
    add_body(Q, b.body_i, -u.transpose() * a.J, -tension);
    add_body(Q, b.body_j, u.transpose() * c.J, -tension);
  }
}

double bump_stop_potential(const Model& model, const VecX& q) {
  double V = 0.0;
  for (const BumpStop& b : model.bump_stops) {
    const double e = excess(b, (point_state(q, {}, b.body_j, b.s_j).p - point_state(q, {}, b.body_i, b.s_i).p).norm());
    V += 0.5 * b.stiffness * e * e;
  }
  return V;
}

}  // namespace loopsim
