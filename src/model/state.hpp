// State {t, q, v, z}: a value, small and copyable (DESIGN.md §7.2).
//   q (7·nb): per body r (3, world position of the COM) then the unit quaternion p (w, x, y, z)
//   v (6·nb): per body ṙ (3, world) then ω' (3, angular velocity in body axes)
//   z (Effects::aux_size()): the effects' auxiliary states (a controller's integral), often empty
#pragma once

#include "common/math.hpp"

namespace loopsim {

struct State {
  double t = 0.0;
  VecX q;
  VecX v;
  VecX z;
};

inline Vec3 body_position(const VecX& q, int b) { return q.segment<3>(7 * b); }
inline Quat body_quaternion(const VecX& q, int b) {
  return Quat(q(7 * b + 3), q(7 * b + 4), q(7 * b + 5), q(7 * b + 6));
}
inline Transform body_pose(const VecX& q, int b) {
  return {body_quaternion(q, b).normalized().toRotationMatrix(), body_position(q, b)};
}
inline void set_body_pose(VecX& q, int b, const Transform& X_WB) {
  q.segment<3>(7 * b) = X_WB.p;
  const Quat p(X_WB.R);
  q.segment<4>(7 * b + 3) << p.w(), p.x(), p.y(), p.z();
}

// q ← q ⊞ dq with dq (6·nb) = per body (δr, δθ): r ← r + δr, p ← p ⊗ exp(δθ/2) (δθ in body axes).
inline void apply_increment(VecX& q, const VecX& dq) {
  const int nb = static_cast<int>(q.size() / 7);
  for (int b = 0; b < nb; ++b) {
    q.segment<3>(7 * b) += dq.segment<3>(6 * b);
    const Quat p = (body_quaternion(q, b) * quat_exp(dq.segment<3>(6 * b + 3))).normalized();
    q.segment<4>(7 * b + 3) << p.w(), p.x(), p.y(), p.z();
  }
}

}  // namespace loopsim
