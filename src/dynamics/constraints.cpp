#include "dynamics/constraints.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "common/numerics.hpp"

namespace loopsim {

namespace {

using Row6 = Eigen::Matrix<double, 1, 6>;
using Jac3 = Eigen::Matrix<double, 3, 6>;

struct BodyFrame {
  Mat3 A = Mat3::Identity();
  Vec3 r = Vec3::Zero();
  bool ground = true;
};

BodyFrame frame_of(const VecX& q, int b) {
  if (b == kGround) return {};
  return {body_quaternion(q, b).normalized().toRotationMatrix(), body_position(q, b), false};
}

// The bodies' rotations at q, computed once per evaluation (ConstraintWorkspace::rotation); a
// term then reads its two frames instead of normalizing and converting two quaternions.
void compute_rotations(const VecX& q, int nb, std::vector<Mat3>& rotation) {
  rotation.resize(nb);
  for (int b = 0; b < nb; ++b) rotation[b] = body_quaternion(q, b).normalized().toRotationMatrix();
}

BodyFrame cached_frame(const VecX& q, const std::vector<Mat3>& rotation, int b) {
  if (b == kGround) return {};
  return {rotation[b], body_position(q, b), false};
}

// World point r + A s and its 3×6 Jacobian [I, −A[s]×].
Vec3 point(const BodyFrame& F, const Vec3& s, Jac3* J) {
  const Vec3 As = F.A * s;
  if (J) {
    J->leftCols<3>().setIdentity();
    J->rightCols<3>() = -F.A * skew(s);
  }
  return F.r + As;
}

// World vector A a and its 3×3 Jacobian wrt δθ: −A[a]×.
Vec3 vector(const BodyFrame& F, const Vec3& a, Mat3* J) {
  if (J) *J = -F.A * skew(a);
  return F.A * a;
}

// Accumulates a 1×6 block of body slot `slot` of row `row` into the sparse values.
inline void add(RowSparse* jac, int row, int slot, const Row6& g) {
  if (!jac || slot < 0) return;
  double* v = jac->valuePtr() + jac->outerIndexPtr()[row] + 6 * slot;
  for (int k = 0; k < 6; ++k) v[k] += g(k);
}

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Value, rate and velocity-only second derivative of a world point or vector fixed in a body.
struct Kin {
  Vec3 val = Vec3::Zero(), dot = Vec3::Zero(), extra = Vec3::Zero();
};

struct BodyMotion {
  BodyFrame F;
  Vec3 rdot = Vec3::Zero();
  Vec3 w = Vec3::Zero();  // world angular velocity A ω'
};

BodyMotion motion_of(const BodyFrame& F, const VecX& v, int b) {
  BodyMotion m{F};
  if (b != kGround) {
    m.rdot = v.segment<3>(6 * b);
    m.w = m.F.A * v.segment<3>(6 * b + 3);
  }
  return m;
}

Kin kin_point(const BodyMotion& m, const Vec3& s) {
  const Vec3 As = m.F.A * s;
  return {m.F.r + As, m.rdot + m.w.cross(As), m.w.cross(m.w.cross(As))};
}

Kin kin_vector(const BodyMotion& m, const Vec3& a) {
  const Vec3 u = m.F.A * a;
  return {u, m.w.cross(u), m.w.cross(m.w.cross(u))};
}

Kin minus(const Kin& a, const Kin& b) { return {a.val - b.val, a.dot - b.dot, a.extra - b.extra}; }

// Second derivative (velocity part) of a·b and its rate.
double dot_extra(const Kin& a, const Kin& b) { return a.extra.dot(b.val) + 2.0 * a.dot.dot(b.dot) + a.val.dot(b.extra); }

}  // namespace

RowSparse make_constraint_jacobian(const Model& model) {
  const int nc = model.ncn();
  RowSparse J(nc, model.ngc());
  if (nc == 0) return J;  // (Eigen's reserve-by-row reads past an empty outer index)
  std::vector<int> per_row(nc);
  for (int r = 0; r < nc; ++r) per_row[r] = 6 * (model.row_ptr[r + 1] - model.row_ptr[r]);
  J.reserve(per_row);
  for (int r = 0; r < nc; ++r)
    for (int k = model.row_ptr[r]; k < model.row_ptr[r + 1]; ++k)
      for (int c = 0; c < 6; ++c) J.insert(r, 6 * model.row_bodies[k] + c) = 0.0;
  J.makeCompressed();
  return J;
}

ConstraintWorkspace::ConstraintWorkspace(const Model& model)
    : angle_reference(model.joints.size(), std::numeric_limits<double>::quiet_NaN()), drivers(model.drivers.size()) {}

void evaluate_velocity_rhs(const Model& model, const ConstraintWorkspace& ws, VecX& nu) {
  nu.setZero(model.ncn());
  for (size_t d = 0; d < model.drivers.size(); ++d) nu(model.drivers[d].row) = ws.drivers[d].rate;
}

namespace {

double joint_coordinate_at(const Joint& j, const BodyFrame& P, const BodyFrame& S, double reference, Row6* g_p, Row6* g_s) {
  const Mat3 C = frame_with_z_axis(j.axis);  // f, g, h in the joint frame
  if (j.type == JointType::Prismatic) {
    Jac3 Jo_p, Jo_s;
    Mat3 Jh;
    const Vec3 o_p = point(P, j.X_PJ.p, &Jo_p), o_s = point(S, j.X_SJ.p, &Jo_s);
    const Vec3 h = vector(P, j.X_PJ.R * C.col(2), &Jh);
    const Vec3 d = o_s - o_p;
    if (g_p) {
      *g_p = -h.transpose() * Jo_p;
      g_p->rightCols<3>() += d.transpose() * Jh;
    }
    if (g_s) *g_s = h.transpose() * Jo_s;
    return h.dot(d);
  }
  // Revolute: θ = atan2(y, x), x = f_p·f_s, y = h_p·(f_p × f_s). With world rotation increments
  // ω_p, ω_s (dv = ω × v for body-fixed v): dx = (ω_p − ω_s)·c, c = f_p × f_s, and
  // dy = ω_p·(h_p × c + f_p × (f_s × h_p)) + ω_s·(f_s × (h_p × f_p)); ω = A δθ maps to body axes.
  const Vec3 f_p = P.A * (j.X_PJ.R * C.col(0));
  const Vec3 h_p = P.A * (j.X_PJ.R * C.col(2));
  const Vec3 f_s = S.A * (j.X_SJ.R * C.col(0));
  const Vec3 c = f_p.cross(f_s);
  const double x = f_p.dot(f_s), y = h_p.dot(c);
  double theta = std::atan2(y, x);
  if (std::isfinite(reference)) theta += kTwoPi * std::round((reference - theta) / kTwoPi);
  const double n2 = x * x + y * y;
  const Vec3 dx_p = c, dx_s = -c;
  const Vec3 dy_p = h_p.cross(c) + f_p.cross(f_s.cross(h_p));
  const Vec3 dy_s = f_s.cross(h_p.cross(f_p));
  if (g_p) {
    g_p->setZero();
    g_p->rightCols<3>() = ((x * dy_p - y * dx_p) / n2).transpose() * P.A;
  }
  if (g_s) {
    g_s->setZero();
    g_s->rightCols<3>() = ((x * dy_s - y * dx_s) / n2).transpose() * S.A;
  }
  return theta;
}

CoordinateRates joint_coordinate_rates_at(const Joint& j, const BodyMotion& P, const BodyMotion& S, double reference) {
  const Mat3 C = frame_with_z_axis(j.axis);
  CoordinateRates out;
  if (j.type == JointType::Prismatic) {
    const Kin h = kin_vector(P, j.X_PJ.R * C.col(2));
    const Kin d = minus(kin_point(S, j.X_SJ.p), kin_point(P, j.X_PJ.p));
    out.value = h.val.dot(d.val);
    out.rate = h.dot.dot(d.val) + h.val.dot(d.dot);
    out.accel_extra = dot_extra(h, d);
    return out;
  }
  // θ = atan2(y, x), x = b·c, y = a·(b×c) with a = h_p, b = f_p, c = f_s;
  // θ̇ = (x ẏ − y ẋ)/n and θ̈_e = (x ÿ_e − y ẍ_e)/n − θ̇ ṅ/n, n = x² + y².
  const Kin a = kin_vector(P, j.X_PJ.R * C.col(2));
  const Kin b = kin_vector(P, j.X_PJ.R * C.col(0));
  const Kin c = kin_vector(S, j.X_SJ.R * C.col(0));
  const double x = b.val.dot(c.val), y = a.val.dot(b.val.cross(c.val));
  const double xd = b.dot.dot(c.val) + b.val.dot(c.dot);
  const double yd = a.dot.dot(b.val.cross(c.val)) + a.val.dot(b.dot.cross(c.val)) + a.val.dot(b.val.cross(c.dot));
  const double xdd = dot_extra(b, c);
  const double ydd = a.extra.dot(b.val.cross(c.val)) + a.val.dot(b.extra.cross(c.val)) + a.val.dot(b.val.cross(c.extra)) +
                     2.0 * (a.dot.dot(b.dot.cross(c.val)) + a.dot.dot(b.val.cross(c.dot)) + a.val.dot(b.dot.cross(c.dot)));
  const double n = x * x + y * y;
  out.value = std::atan2(y, x);
  if (std::isfinite(reference)) out.value += kTwoPi * std::round((reference - out.value) / kTwoPi);
  out.rate = (x * yd - y * xd) / n;
  out.accel_extra = (x * ydd - y * xdd) / n - out.rate * (2.0 * x * xd + 2.0 * y * yd) / n;
  return out;
}

}  // namespace

double joint_coordinate(const Model& model, int joint, const VecX& q, double reference, Row6* g_p, Row6* g_s) {
  const Joint& j = model.joints[joint];
  return joint_coordinate_at(j, frame_of(q, j.body_p), frame_of(q, j.body_s), reference, g_p, g_s);
}

CoordinateRates joint_coordinate_rates(const Model& model, int joint, const VecX& q, const VecX& v, double reference) {
  const Joint& j = model.joints[joint];
  return joint_coordinate_rates_at(j, motion_of(frame_of(q, j.body_p), v, j.body_p), motion_of(frame_of(q, j.body_s), v, j.body_s),
                                   reference);
}

void evaluate_gamma(const Model& model, const VecX& q, const VecX& v, ConstraintWorkspace& ws, VecX& gamma) {
  gamma.resize(model.ncn());
  compute_rotations(q, model.nb(), ws.rotation);
  auto motion = [&](int b) { return motion_of(cached_frame(q, ws.rotation, b), v, b); };
  auto rates = [&](int joint) {
    const Joint& j = model.joints[joint];
    return joint_coordinate_rates_at(j, motion(j.body_p), motion(j.body_s), ws.angle_reference[joint]);
  };
  for (const ConstraintTerm& t : model.terms) {
    const int r = t.row;
    if (t.kind == PrimitiveKind::Coordinate) {
      const Coupling& c = model.couplings[t.owner];
      const auto l = rates(c.leader);
      const auto f = rates(c.follower);
      gamma(r) = -(f.accel_extra - c.ratio * l.accel_extra);
      continue;
    }
    if (t.kind == PrimitiveKind::Driver) {
      const Driver& d = model.drivers[t.owner];
      const auto c = rates(d.joint);
      gamma(r) = -c.accel_extra + ws.drivers[t.owner].accel;
      continue;
    }
    const BodyMotion Mi = motion(t.bodies[0]), Mj = motion(t.bodies[1]);
    switch (t.kind) {
      case PrimitiveKind::Point: {
        gamma.segment<3>(r) = -minus(kin_point(Mj, t.s_j), kin_point(Mi, t.s_i)).extra;
        break;
      }
      case PrimitiveKind::Dot1:
        gamma(r) = -dot_extra(kin_vector(Mi, t.a_i), kin_vector(Mj, t.a_j));
        break;
      case PrimitiveKind::Dot2:
        gamma(r) = -dot_extra(kin_vector(Mi, t.a_i), minus(kin_point(Mj, t.s_j), kin_point(Mi, t.s_i)));
        break;
      case PrimitiveKind::Distance: {
        const Kin d = minus(kin_point(Mj, t.s_j), kin_point(Mi, t.s_i));
        gamma(r) = -(d.dot.squaredNorm() + d.val.dot(d.extra)) / t.length;
        break;
      }
      case PrimitiveKind::Coordinate:
      case PrimitiveKind::Driver:
        break;
    }
  }
}

void evaluate_constraints(const Model& model, const VecX& q, ConstraintWorkspace& ws, VecX& phi, RowSparse* jac) {
  phi.resize(model.ncn());
  if (jac) std::fill(jac->valuePtr(), jac->valuePtr() + jac->nonZeros(), 0.0);
  compute_rotations(q, model.nb(), ws.rotation);
  auto frame = [&](int b) { return cached_frame(q, ws.rotation, b); };
  auto coordinate = [&](int joint, double reference, Row6* g_p, Row6* g_s) {
    const Joint& j = model.joints[joint];
    return joint_coordinate_at(j, frame(j.body_p), frame(j.body_s), reference, g_p, g_s);
  };
  for (const ConstraintTerm& t : model.terms) {
    const int r = t.row;
    if (t.kind == PrimitiveKind::Coordinate) {
      const Coupling& c = model.couplings[t.owner];
      Row6 gl_p, gl_s, gf_p, gf_s;
      const double ql = coordinate(c.leader, ws.angle_reference[c.leader], &gl_p, &gl_s);
      const double qf = coordinate(c.follower, ws.angle_reference[c.follower], &gf_p, &gf_s);
      if (model.joints[c.leader].type != JointType::Prismatic) ws.angle_reference[c.leader] = ql;
      if (model.joints[c.follower].type != JointType::Prismatic) ws.angle_reference[c.follower] = qf;
      phi(r) = qf - c.ratio * ql - c.offset;
      add(jac, r, t.slots[0], -c.ratio * gl_p);
      add(jac, r, t.slots[1], -c.ratio * gl_s);
      add(jac, r, t.slots[2], gf_p);
      add(jac, r, t.slots[3], gf_s);
      continue;
    }
    if (t.kind == PrimitiveKind::Driver) {
      const Driver& d = model.drivers[t.owner];
      Row6 g_p, g_s;
      const double qj = coordinate(d.joint, ws.angle_reference[d.joint], &g_p, &g_s);
      if (model.joints[d.joint].type != JointType::Prismatic) ws.angle_reference[d.joint] = qj;
      phi(r) = qj - ws.drivers[t.owner].value;
      add(jac, r, t.slots[0], g_p);
      add(jac, r, t.slots[1], g_s);
      continue;
    }
    const BodyFrame Fi = frame(t.bodies[0]), Fj = frame(t.bodies[1]);
    switch (t.kind) {
      case PrimitiveKind::Point: {
        Jac3 Ji, Jj;
        const Vec3 d = point(Fj, t.s_j, &Jj) - point(Fi, t.s_i, &Ji);
        phi.segment<3>(r) = d;
        for (int k = 0; k < 3; ++k) {
          add(jac, r + k, t.slots[0], -Ji.row(k));
          add(jac, r + k, t.slots[1], Jj.row(k));
        }
        break;
      }
      case PrimitiveKind::Dot1: {
        Mat3 Ji, Jj;
        const Vec3 ui = vector(Fi, t.a_i, &Ji), uj = vector(Fj, t.a_j, &Jj);
        phi(r) = ui.dot(uj);
        Row6 gi = Row6::Zero(), gj = Row6::Zero();
        gi.rightCols<3>() = uj.transpose() * Ji;
        gj.rightCols<3>() = ui.transpose() * Jj;
        add(jac, r, t.slots[0], gi);
        add(jac, r, t.slots[1], gj);
        break;
      }
      case PrimitiveKind::Dot2: {
        Jac3 JPi, JPj;
        Mat3 Ju;
        const Vec3 d = point(Fj, t.s_j, &JPj) - point(Fi, t.s_i, &JPi);
        const Vec3 u = vector(Fi, t.a_i, &Ju);
        phi(r) = u.dot(d);
        Row6 gi = -u.transpose() * JPi;
        gi.rightCols<3>() += d.transpose() * Ju;
        add(jac, r, t.slots[0], gi);
        add(jac, r, t.slots[1], u.transpose() * JPj);
        break;
      }
      case PrimitiveKind::Distance: {
        Jac3 JPi, JPj;
        const Vec3 d = point(Fj, t.s_j, &JPj) - point(Fi, t.s_i, &JPi);
        phi(r) = (d.squaredNorm() - t.length * t.length) / (2.0 * t.length);
        const Eigen::Matrix<double, 1, 3> g = d.transpose() / t.length;
        add(jac, r, t.slots[0], -g * JPi);
        add(jac, r, t.slots[1], g * JPj);
        break;
      }
      case PrimitiveKind::Coordinate:
      case PrimitiveKind::Driver:
        break;
    }
  }
}

void evaluate_constraint_rounding(const Model& model, const VecX& q, const ConstraintWorkspace& ws, VecX& floor) {
  using numerics::gamma;
  floor.setZero(model.ncn());
  // Componentwise magnitude of the world point r + A s: |r| + |A||s|.
  auto point_mag = [&](const BodyFrame& F, const Vec3& s) -> Vec3 { return F.r.cwiseAbs() + F.A.cwiseAbs() * s.cwiseAbs(); };
  auto coordinate_mag = [&](int joint) {
    const Joint& j = model.joints[joint];
    if (j.type == JointType::Prismatic) {
      const BodyFrame P = frame_of(q, j.body_p), S = frame_of(q, j.body_s);
      return gamma(32) * (point_mag(P, j.X_PJ.p) + point_mag(S, j.X_SJ.p)).norm();
    }
    const double reference = ws.angle_reference[joint];
    return gamma(32) * ((std::isfinite(reference) ? std::abs(reference) : 0.0) + 1.0);
  };
  for (const ConstraintTerm& t : model.terms) {
    const int r = t.row;
    if (t.kind == PrimitiveKind::Coordinate) {
      const Coupling& c = model.couplings[t.owner];
      floor(r) = coordinate_mag(c.follower) + std::abs(c.ratio) * coordinate_mag(c.leader) + gamma(2) * std::abs(c.offset);
      continue;
    }
    if (t.kind == PrimitiveKind::Driver) {
      floor(r) = coordinate_mag(model.drivers[t.owner].joint) + gamma(1) * std::abs(ws.drivers[t.owner].value);
      continue;
    }
    const BodyFrame Fi = frame_of(q, t.bodies[0]), Fj = frame_of(q, t.bodies[1]);
    const Vec3 m = point_mag(Fj, t.s_j) + point_mag(Fi, t.s_i);
    switch (t.kind) {
      case PrimitiveKind::Point:
        floor.segment<3>(r) = gamma(16) * m;
        break;
      case PrimitiveKind::Dot1:
        floor(r) = gamma(29) * t.a_i.norm() * t.a_j.norm();
        break;
      case PrimitiveKind::Dot2:
        floor(r) = gamma(32) * t.a_i.norm() * m.norm();
        break;
      case PrimitiveKind::Distance:
        // (d·d − L²)/(2L) ≈ |d| − L near the manifold: the error of d plus that of d·d − L².
        floor(r) = gamma(16) * m.norm() + gamma(5) * t.length;
        break;
      case PrimitiveKind::Coordinate:
      case PrimitiveKind::Driver:
        break;
    }
  }
}

}  // namespace loopsim
