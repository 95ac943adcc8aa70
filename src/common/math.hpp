// Small geometric vocabulary shared by every layer: vectors, rotations and rigid transforms.
// Conventions (README "Conventions"): X_AB is the pose of frame B in frame A, so that
// p_A = X_AB * p_B; rotations are proper orthonormal matrices; quaternions are (w, x, y, z).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace loopsim {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

// Rigid transform X_AB: rotation R_AB and the origin of B in A, p_AB.
struct Transform {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();

  static Transform identity() { return {}; }
  Vec3 operator*(const Vec3& p_B) const { return R * p_B + p; }
  Transform operator*(const Transform& X_BC) const { return {R * X_BC.R, R * X_BC.p + p}; }
  Transform inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
};

// URDF's roll-pitch-yaw: R = Rz(yaw) · Ry(pitch) · Rx(roll) (fixed axes x, then y, then z).
inline Mat3 rotation_from_rpy(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

inline Mat3 skew(const Vec3& a) {
  Mat3 S;
  S << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return S;
}

// A unit vector perpendicular to the unit vector a (a fixed, deterministic choice).
inline Vec3 any_perpendicular(const Vec3& a) {
  const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return a.cross(helper).normalized();
}

// Rotation whose third column is the unit vector h (the joint axis): columns (f, g, h) right-handed.
inline Mat3 frame_with_z_axis(const Vec3& h) {
  const Vec3 z = h.normalized();
  const Vec3 x = any_perpendicular(z);
  Mat3 F;
  F.col(0) = x;
  F.col(1) = z.cross(x);
  F.col(2) = z;
  return F;
}

// Exponential map of a rotation vector (body-frame increment δθ) as a unit quaternion.
inline Quat quat_exp(const Vec3& theta) {
  const double angle = theta.norm();
  if (angle < 1e-12) return Quat(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  return Quat(Eigen::AngleAxisd(angle, theta / angle));
}

}  // namespace loopsim
