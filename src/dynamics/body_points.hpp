// Body points and forces at them, shared by the force elements (effects.hpp).
//
// A point fixed in body b at s (body frame) is P = r + A s; its velocity is Ṗ = ṙ + A(ω' × s) and
// its Jacobian with respect to the increments (δr, δθ) of README "Conventions" is [I  −A[s]×].
// A world force F at P does the virtual work Fᵀ δP, so it adds [I  −A[s]×]ᵀ F = [F; s × (Aᵀ F)]
// to the body's generalized forces (the torque in body axes); a force of magnitude F along a
// scalar ℓ with gradient g adds F gᵀ.
#pragma once

#include "common/math.hpp"
#include "model/model.hpp"
#include "model/state.hpp"

namespace loopsim {

using Row6 = Eigen::Matrix<double, 1, 6>;

// World point P, its velocity, and dP/d(δr, δθ) (3 × 6). The ground (b = kGround) has s in world.
struct PointState {
  Vec3 p = Vec3::Zero(), v = Vec3::Zero();
  Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
};

inline PointState point_state(const VecX& q, const VecX& v, int b, const Vec3& s) {
  PointState out;
  if (b == kGround) {
    out.p = s;
    return out;
  }
  const Transform X = body_pose(q, b);
  out.p = X * s;
  out.J.leftCols<3>().setIdentity();
  out.J.rightCols<3>() = -X.R * skew(s);
  if (v.size() > 0) out.v = out.J * v.segment<6>(6 * b);
  return out;
}

// Q_b += F·g (a force F along a scalar whose gradient for body b is g).
inline void add_body(VecX& Q, int b, const Row6& g, double F) {
  if (b != kGround) Q.segment<6>(6 * b) += F * g.transpose();
}

// Q_b += the generalized force of the world force F at the world point P and the world torque T.
inline void add_world_force(const VecX& q, VecX& Q, int b, const Vec3& P, const Vec3& F, const Vec3& T = Vec3::Zero()) {
  if (b == kGround) return;
  const Transform X = body_pose(q, b);
  Q.segment<3>(6 * b) += F;
  Q.segment<3>(6 * b + 3) += X.R.transpose() * ((P - X.p).cross(F) + T);
}

}  // namespace loopsim
