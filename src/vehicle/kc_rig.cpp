#include "vehicle/kc_rig.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/error.hpp"
#include "dynamics/body_points.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_elements.hpp"
#include "dynamics/kinematics.hpp"
#include "solver/assembly.hpp"
#include "solver/equilibrium.hpp"
#include "solver/mobility.hpp"

namespace loopsim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
double deg(double rad) { return rad * 180.0 / kPi; }

using Grad = Eigen::Matrix<double, 1, Eigen::Dynamic>;

struct Wheel {
  int tire = 0, body = kGround;
  Vec3 center = Vec3::Zero(), axis = Vec3::UnitY();  // body frame
  double radius = 0.0, vertical_stiffness = kNaN;
  double side = 1.0;  // +1 left (y > 0 in C), −1 right
};

// What is measured of a wheel at a pose, in the chassis frame C at design.
struct WheelPose {
  Vec3 center, contact;
  double steer = 0.0, camber = 0.0;  // rad: steer > 0 pointing left; camber < 0 top inward
};

class Rig {
 public:
  Rig(const Model& model, const KcOptions& o) : model_(model) {
    const int cl = model.find_link(o.chassis);
    if (cl < 0 || model.links[cl].body == kGround)
      throw InputError({model.file, 0}, "the K&C rig clamps the link '" + o.chassis + "', which " +
                                            (cl < 0 ? "the model has not" : "is welded to the ground") + " (--chassis names another)");
    chassis_ = model.links[cl].body;
    VecX q = forward_kinematics(model);
    AssemblyOptions ao;
    if (!assemble_positions(model, q, ao).converged) throw std::runtime_error("the design pose does not assemble");
    q0_ = q;
    X_WC_ = body_pose(q0_, chassis_) * model.links[cl].X_BL;
    for (size_t t = 0; t < model.tires.size(); ++t) {
      const Tire& tire = model.tires[t];
      Wheel w;
      w.tire = static_cast<int>(t);
      w.body = tire.body;
      w.center = tire.center;
      w.axis = tire.axis.normalized();
      w.radius = tire.radius;
      if (auto g = tire.groups.find("vertical"); g != tire.groups.end())
        if (auto k = g->second.find("stiffness"); k != g->second.end()) w.vertical_stiffness = k->second;
      w.side = in_chassis(point(q0_, w.body, w.center)).y() > 0 ? 1.0 : -1.0;
      wheels_.push_back(w);
    }
    // The axle: the tyres with the largest (front) or smallest (rear) x in C.
    std::vector<double> xs;
    for (const Wheel& w : wheels_) xs.push_back(in_chassis(point(q0_, w.body, w.center)).x());
    if (xs.size() < 2) throw InputError({model.file, 0}, "the K&C rig needs the axle's two <tire>s; the model has " + std::to_string(xs.size()));
    const auto [mn, mx] = std::minmax_element(xs.begin(), xs.end());
    const double mid = 0.5 * (*mn + *mx);
    for (size_t i = 0; i < wheels_.size(); ++i) {
      const bool on = o.axle == "front" ? xs[i] > mid : xs[i] < mid;
      if (!on) continue;
      int& slot = wheels_[i].side > 0 ? left_ : right_;
      if (slot >= 0)
        throw InputError({model.file, 0}, "the " + o.axle + " axle has more than one tyre on one side ('" + model.tires[slot].name +
                                              "', '" + model.tires[i].name + "')");
      slot = static_cast<int>(i);
    }
    if (left_ < 0 || right_ < 0) throw InputError({model.file, 0}, "the " + o.axle + " axle needs a left and a right <tire>");
    const Vec3 cL = centre(q0_, left_), cR = centre(q0_, right_);
    track_ = cL.y() - cR.y();
    wheelbase_ = *mx - *mn;
    std::vector<int> redundant;
    constraint_rank(model, q0_, MobilityOptions{}.rank_tolerance, &redundant);
    active_.assign(model.ncn(), 1);
    for (int r : redundant) active_[r] = 0;
    drivers_.assign(model.drivers.size(), DriverMotion{});
    // The steering driver of this axle: the one whose coordinate turns the axle's wheels.
    for (size_t d = 0; d < model.drivers.size() && steer_driver_ < 0; ++d) {
      drivers_[d].value = 1e-3;
      const Point p = solve_point({}, "steer probe");
      drivers_[d].value = 0.0;
      if (std::abs(pose(p.q, left_).steer) > 1e-5) steer_driver_ = static_cast<int>(d);
    }
    effects_.springs = !model.spring_dampers.empty();
    effects_.bumpstops = !model.bump_stops.empty();
    effects_.antiroll = !model.antiroll_bars.empty();
    for (const AntiRollBar& bar : model.antiroll_bars) effects_.antiroll_offsets.push_back(antiroll_height_difference(bar, q0_));
  }

  double track() const { return track_; }
  double wheelbase() const { return wheelbase_; }
  int steer_driver() const { return steer_driver_; }
  int left() const { return left_; }
  int right() const { return right_; }
  const Wheel& wheel(int i) const { return wheels_[i]; }
  const VecX& design() const { return q0_; }
  double rack_limit() const {
    if (steer_driver_ < 0) return kNaN;
    const Joint& j = model_.joints[model_.drivers[steer_driver_].joint];
    if (!j.limits) return 0.01;  // no limits in the file: ±10 mm
    return std::min(std::abs(j.limits->lower), std::abs(j.limits->upper));
  }

  struct Point {
    VecX q;
    std::vector<double> fz;  // pad force on each wheel, N, upward
  };

  // The pads at design + dz (per wheel of the axle: left, right), the steering driver at `rack`;
  // with `elastic` false none of the suspension's elements act, only `applied` (when given).
  Point solve(double dz_left, double dz_right, double rack, bool with_bars, const std::string& what, bool elastic = true,
              const KcLoad& applied = {}) {
    if (steer_driver_ >= 0) drivers_[steer_driver_].value = rack;
    std::vector<double> dz(wheels_.size(), 0.0);
    dz[left_] = dz_left;
    dz[right_] = dz_right;
    Effects e = elastic ? effects_ : Effects{};
    e.antiroll = e.antiroll && with_bars;
    Point p = solve_point(dz, what, &e, applied);
    if (steer_driver_ >= 0) drivers_[steer_driver_].value = 0.0;
    return p;
  }

  WheelPose pose(const VecX& q, int i) const {
    const Wheel& w = wheels_[i];
    WheelPose out;
    out.center = centre(q, i);
    const Vec3 a = X_WC_.R.transpose() * (body_pose(q, w.body).R * w.axis);
    const Vec3 a_left = a.y() >= 0 ? a : Vec3(-a);  // the spin axis pointing left
    const Vec3 a_out = w.side * a_left;
    out.steer = std::atan2(-a_left.x(), a_left.y());
    out.camber = -std::asin(std::clamp(a_out.z(), -1.0, 1.0));
    const Vec3 down = (-Vec3::UnitZ() + a.z() * a).normalized();  // in the wheel plane
    out.contact = out.center + w.radius * down;
    return out;
  }

  Vec3 in_chassis(const Vec3& p_world) const { return X_WC_.R.transpose() * (p_world - X_WC_.p); }
  Vec3 direction_in_chassis(const Vec3& d_world) const { return X_WC_.R.transpose() * d_world; }
  Vec3 point_in_chassis(const VecX& q, int body, const Vec3& s) const { return in_chassis(point(q, body, s)); }

 private:
  static Vec3 point(const VecX& q, int body, const Vec3& s) { return body == kGround ? s : body_pose(q, body) * s; }
  Vec3 centre(const VecX& q, int i) const { return in_chassis(point(q, wheels_[i].body, wheels_[i].center)); }

  // A held coordinate k of a body point, in C at design.
  HeldScalar hold_point(const std::string& name, int body, const Vec3& s, int k, double target) const {
    const Transform X = X_WC_;
    const int n = model_.ngc();
    return {name,
            [=](const VecX& q, Grad* g) {
              const PointState ps = point_state(q, VecX(), body, s);
              if (g) {
                g->setZero(n);
                g->segment<6>(6 * body) = (X.R.transpose() * ps.J).row(k);
              }
              return (X.R.transpose() * (ps.p - X.p))(k);
            },
            target};
  }

  Point solve_point(const std::vector<double>& dz, const std::string& what, const Effects* e = nullptr, const KcLoad& applied = {}) {
    std::vector<HeldScalar> held;
    // The clamp: the chassis frame's origin (x, y, z), the tip of its x axis (y, z), of its y axis (z).
    const Transform X_BC = body_pose(q0_, chassis_).inverse() * X_WC_;
    const Vec3 o = X_BC.p, ex = X_BC * Vec3::UnitX(), ey = X_BC * Vec3::UnitY();
    const Vec3 o0 = in_chassis(point(q0_, chassis_, o)), ex0 = in_chassis(point(q0_, chassis_, ex)),
               ey0 = in_chassis(point(q0_, chassis_, ey));
    for (int k = 0; k < 3; ++k) held.push_back(hold_point("chassis clamp", chassis_, o, k, o0(k)));
    held.push_back(hold_point("chassis clamp", chassis_, ex, 1, ex0.y()));
    held.push_back(hold_point("chassis clamp", chassis_, ex, 2, ex0.z()));
    held.push_back(hold_point("chassis clamp", chassis_, ey, 2, ey0.z()));
    for (size_t i = 0; i < wheels_.size(); ++i)
      held.push_back(hold_point("pad", wheels_[i].body, wheels_[i].center, 2, centre(q0_, static_cast<int>(i)).z() + (dz.empty() ? 0.0 : dz[i])));
    EquilibriumOptions eo;
    eo.force_tolerance = 1e-7;
    eo.constraint_tolerance = 1e-12;
    eo.active_rows = active_;
    eo.drivers = drivers_;
    eo.applied = applied;
    VecX q = warm_.size() ? warm_ : q0_;
    const Effects none;
    const EquilibriumResult r = solve_equilibrium(model_, e ? *e : none, q, held, eo);
    if (!r.converged) {
      std::ostringstream m;
      m << "the K&C rig point '" << what << "' did not converge in " << r.iterations << " Newton steps (residual force "
        << r.force_residual << " N, constraint " << r.constraint_residual
        << (r.constraint_residual > 1e-6 ? "): the pads or the steering ask for a pose the suspension cannot reach (a smaller range?)" : ")");
      throw std::runtime_error(m.str());
    }
    warm_ = q;
    Point p;
    p.q = q;
    for (size_t i = 0; i < wheels_.size(); ++i) p.fz.push_back(-r.held_multipliers(6 + static_cast<int>(i)));
    return p;
  }

  const Model& model_;
  Effects effects_;
  VecX q0_, warm_;
  int chassis_ = kGround;
  Transform X_WC_;
  std::vector<Wheel> wheels_;
  int left_ = -1, right_ = -1, steer_driver_ = -1;
  double track_ = 0.0, wheelbase_ = 0.0;
  std::vector<char> active_;
  std::vector<DriverMotion> drivers_;
};

// Toe-in of a wheel (rad) from its steer angle: the left wheel toes in when it points right.
double toe_in(const Wheel& w, double steer) { return -w.side * steer; }

// The twist of a body between two poses qa → qb (a unit change of the parameter spans 2·h):
// ω (C axes) and the velocity of the point at C's origin.
struct Twist {
  Vec3 w, v;
};

}  // namespace

size_t KcTable::index(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw std::out_of_range("K&C table '" + event + "' has no column '" + name + "'");
  return static_cast<size_t>(it - columns.begin());
}

std::vector<double> KcTable::column(const std::string& name) const {
  const size_t c = index(name);
  std::vector<double> out;
  for (const auto& r : rows) out.push_back(r[c]);
  return out;
}

double KcReport::figure(const std::string& key) const {
  for (const KcFigure& f : figures)
    if (f.key == key) return f.value;
  return kNaN;
}

KcHeld kc_hold(const Model& model, const KcOptions& o, double dz_left, double dz_right, double rack, const std::vector<KcLoad>& applied) {
  if (o.axle != "front" && o.axle != "rear") throw InputError({"--axle", 0}, "the axle is 'front' or 'rear', not '" + o.axle + "'");
  Rig rig(model, o);
  KcHeld out;
  const int L = rig.left(), R = rig.right();
  out.left_tire = rig.wheel(L).tire;
  out.right_tire = rig.wheel(R).tire;
  const Rig::Point p = rig.solve(dz_left, dz_right, rack, true, "held point");
  out.q = p.q;
  out.elastic = {p.fz[L], p.fz[R]};
  for (size_t k = 0; k < applied.size(); ++k) {
    const Rig::Point pk = rig.solve(dz_left, dz_right, rack, true, "held point, load " + std::to_string(k + 1), false, applied[k]);
    out.applied.push_back({pk.fz[L], pk.fz[R]});
  }
  return out;
}

KcReport run_kc(const Model& model, const KcOptions& o) {
  if (o.axle != "front" && o.axle != "rear") throw InputError({"--axle", 0}, "the axle is 'front' or 'rear', not '" + o.axle + "'");
  if (o.points < 3 || o.points % 2 == 0 || o.points > 10001)
    throw InputError({"--points", 0}, "the points per event must be odd, from 3 to 10001");
  // Ranges are ± around the design position: positive and finite (NaN would reach the solver).
  if (!(o.travel > 0.0 && std::isfinite(o.travel))) throw InputError({"--travel", 0}, "the wheel travel must be a positive number of metres");
  if (!(o.roll_deg > 0.0 && o.roll_deg < 90.0)) throw InputError({"--roll", 0}, "the roll angle must be between 0 and 90 degrees");
  if (!std::isnan(o.rack) && !(o.rack > 0.0 && std::isfinite(o.rack)))
    throw InputError({"--rack", 0}, "the steering travel must be a positive number (m or rad)");
  for (const std::string& e : o.events)
    if (e != "parallel" && e != "roll" && e != "steer")
      throw InputError({"--events", 0}, "unknown K&C event '" + e + "' (known: parallel, roll, steer)");
  Rig rig(model, o);
  KcReport rep;
  rep.axle = o.axle;
  rep.track = rig.track();
  rep.wheelbase = rig.wheelbase();
  const int L = rig.left(), R = rig.right();
  const Wheel &wl = rig.wheel(L), &wr = rig.wheel(R);
  const WheelPose pl0 = rig.pose(rig.design(), L), pr0 = rig.pose(rig.design(), R);
  const double t = rep.track;
  auto add = [&](const std::string& key, const std::string& unit, const std::string& what, double v) {
    rep.figures.push_back({key, unit, what, v});
  };
  // Everything measured at one rig point, per side.
  auto side_columns = [](const std::string& s) {
    return std::vector<std::string>{s + "_travel_m", s + "_toe_deg", s + "_camber_deg", s + "_steer_deg", s + "_half_track_change_m",
                                    s + "_wheel_force_N"};
  };
  auto side_values = [&](const Rig::Point& p, int i, const WheelPose& p0) {
    const WheelPose w = rig.pose(p.q, i);
    const Wheel& wh = rig.wheel(i);
    return std::vector<double>{w.center.z() - p0.center.z(), deg(toe_in(wh, w.steer)), deg(w.camber), deg(w.steer),
                               wh.side * (w.contact.y() - p0.contact.y()), p.fz[i]};
  };
  auto sweep = [&](const std::string& event, const std::string& param, double range, auto&& point_of) {
    KcTable tab;
    tab.event = event;
    tab.columns = {param};
    for (const auto& c : side_columns("left")) tab.columns.push_back(c);
    for (const auto& c : side_columns("right")) tab.columns.push_back(c);
    for (int k = 0; k < o.points; ++k) {
      const double x = -range + 2.0 * range * k / (o.points - 1);
      const Rig::Point p = point_of(x, event + " at " + param + " = " + std::to_string(x));
      std::vector<double> row{x};
      for (double v : side_values(p, L, pl0)) row.push_back(v);
      for (double v : side_values(p, R, pr0)) row.push_back(v);
      tab.rows.push_back(std::move(row));
    }
    return tab;
  };
  const bool want_parallel = std::find(o.events.begin(), o.events.end(), "parallel") != o.events.end();
  const bool want_roll = std::find(o.events.begin(), o.events.end(), "roll") != o.events.end();
  const bool want_steer = std::find(o.events.begin(), o.events.end(), "steer") != o.events.end() && rig.steer_driver() >= 0;

  // --- figures at design: parallel travel ±h -------------------------------------------------
  const double h = 1e-3;
  const Rig::Point p_up = rig.solve(h, h, 0.0, true, "parallel +1 mm"), p_dn = rig.solve(-h, -h, 0.0, true, "parallel -1 mm");
  const Rig::Point p0 = rig.solve(0.0, 0.0, 0.0, true, "design");
  auto slope = [&](auto&& f) { return (f(p_up) - f(p_dn)) / (2 * h); };
  auto both = [&](auto&& f) { return 0.5 * (f(L) + f(R)); };
  add("bump_steer_deg_per_m", "°/m", "toe-in change per parallel wheel travel (left/right mean)",
      both([&](int i) { return slope([&](const Rig::Point& p) { return deg(toe_in(rig.wheel(i), rig.pose(p.q, i).steer)); }); }));
  add("bump_camber_deg_per_m", "°/m", "camber change per parallel wheel travel",
      both([&](int i) { return slope([&](const Rig::Point& p) { return deg(rig.pose(p.q, i).camber); }); }));
  const double dtrack = both([&](int i) { return slope([&](const Rig::Point& p) { return rig.wheel(i).side * rig.pose(p.q, i).contact.y(); }); });
  add("half_track_change_per_travel", "m/m", "contact-patch lateral motion (outward) per wheel travel", dtrack);
  add("roll_centre_height_m", "m", "kinematic, above the ground: (t/2)·d(half track)/dz", 0.5 * t * dtrack);
  const double wheel_rate = both([&](int i) { return slope([&](const Rig::Point& p) { return p.fz[i]; }); });
  add("wheel_rate_N_per_m", "N/m", "pad force per parallel wheel travel (springs, bars, stops)", wheel_rate);
  const double kt = 0.5 * (wl.vertical_stiffness + wr.vertical_stiffness);
  add("tyre_vertical_stiffness_N_per_m", "N/m", "from the model's <tire><vertical stiffness>", kt);
  add("ride_rate_N_per_m", "N/m", "wheel rate in series with the tyre", wheel_rate * kt / (wheel_rate + kt));
  const double sprung = both([&](int i) { return p0.fz[i]; });
  add("sprung_corner_load_N", "N", "pad force at design from the springs' preload alone (the sprung weight they carry)", sprung);
  const double g0 = 9.80665;
  add("ride_frequency_hz", "Hz", "√(wheel rate / sprung corner mass) / 2π", std::sqrt(wheel_rate / (sprung / g0)) / (2 * kPi));
  add("ride_frequency_with_tyre_hz", "Hz", "√(ride rate / sprung corner mass) / 2π",
      std::sqrt(wheel_rate * kt / (wheel_rate + kt) / (sprung / g0)) / (2 * kPi));
  // Motion ratios dℓ/dz of the elements that move with this axle's wheels.
  for (const SpringDamper& s : model.spring_dampers) {
    auto len = [&](const Rig::Point& p) {
      return (rig.point_in_chassis(p.q, s.body_i, s.s_i) - rig.point_in_chassis(p.q, s.body_j, s.s_j)).norm();
    };
    const double mr = -slope(len);  // > 0: shortens in jounce
    if (std::abs(mr) > 1e-6) add("motion_ratio." + s.name, "m/m", "spring-damper shortening per parallel wheel travel", mr);
  }
  for (const AntiRollBar& bar : model.antiroll_bars) {
    const double mr = (antiroll_height_difference(bar, p_up.q) - antiroll_height_difference(bar, p_dn.q)) / (2 * h);
    auto one_side = [&](double zl, double zr) { return antiroll_height_difference(bar, rig.solve(zl, zr, 0.0, true, "bar ratio").q); };
    const double r_left = (one_side(h, 0) - one_side(-h, 0)) / (2 * h);
    if (std::abs(r_left) > 1e-6 || std::abs(mr) > 1e-6)
      add("motion_ratio." + bar.name, "m/m", "vertical motion of the bar's left end per left wheel travel", r_left);
  }
  // --- roll stiffness ---------------------------------------------------------------------------
  const double dphi = 0.05 * kPi / 180;
  auto roll_point = [&](double phi, bool bars, const std::string& what) {
    const double z = 0.5 * t * std::tan(phi);
    return rig.solve(-z, z, 0.0, bars, what);
  };
  struct RollPair {
    Rig::Point plus, minus;
    double stiffness;
  };
  auto roll_stiffness = [&](bool bars) {
    RollPair r{roll_point(dphi, bars, "roll +0.05°"), roll_point(-dphi, bars, "roll -0.05°"), 0.0};
    const double Ma = 0.5 * t * (r.plus.fz[R] - r.plus.fz[L]), Mb = 0.5 * t * (r.minus.fz[R] - r.minus.fz[L]);
    r.stiffness = (Ma - Mb) / (2 * dphi);
    return r;
  };
  const RollPair roll = roll_stiffness(true);
  const double k_roll = roll.stiffness, k_springs = roll_stiffness(false).stiffness;
  add("roll_stiffness_N_m_per_rad", "N·m/rad", "roll moment of the pad forces per roll angle", k_roll);
  add("roll_stiffness_springs_N_m_per_rad", "N·m/rad", "the same with the anti-roll bars removed", k_springs);
  add("roll_stiffness_bars_N_m_per_rad", "N·m/rad", "the difference: the anti-roll bars' share", k_roll - k_springs);
  {
    const WheelPose a_l = rig.pose(roll.plus.q, L), b_l = rig.pose(roll.minus.q, L), a_r = rig.pose(roll.plus.q, R),
                    b_r = rig.pose(roll.minus.q, R);
    // Roll steer: the mean road-wheel steer angle per roll angle (> 0: steering left when rolling right-down).
    add("roll_steer_rad_per_rad", "rad/rad", "mean steer angle per roll angle (right side down)",
        0.5 * ((a_l.steer - b_l.steer) + (a_r.steer - b_r.steer)) / (2 * dphi));
    add("roll_camber_rad_per_rad", "rad/rad", "left camber change per roll angle (body right side down)", (a_l.camber - b_l.camber) / (2 * dphi));
  }
  // --- steering axis (an axle its driver steers) -----------------------------------------------
  if (rig.steer_driver() >= 0) {
    const double dr = 0.5e-3;
    const Rig::Point s_up = rig.solve(0, 0, dr, true, "rack +0.5 mm"), s_dn = rig.solve(0, 0, -dr, true, "rack -0.5 mm");
    auto twist = [&](const Rig::Point& a, const Rig::Point& b, int i, double span) {
      const int body = rig.wheel(i).body;
      const Transform Xa = body_pose(a.q, body), Xb = body_pose(b.q, body);
      const Eigen::AngleAxisd aa(Eigen::Matrix3d(Xb.R * Xa.R.transpose()));
      Twist tw;
      tw.w = rig.direction_in_chassis(aa.angle() * aa.axis()) / span;
      // The velocity of the body point passing C's origin: v_O = v_c − ω × c for any body point c.
      const Vec3 c_a = rig.point_in_chassis(a.q, body, Vec3::Zero()), c_b = rig.point_in_chassis(b.q, body, Vec3::Zero());
      tw.v = (c_b - c_a) / span - tw.w.cross(0.5 * (c_a + c_b));
      return tw;
    };
    for (int i : {L, R}) {
      const std::string s = i == L ? "left" : "right";
      const Twist ta = twist(s_dn, s_up, i, 2 * dr), tb = twist(p_dn, p_up, i, 2 * h);
      // The zero-pitch screw α·ta + β·tb nearest to vertical: (αω_a + βω_b)·(αv_a + βv_b) = 0.
      const double A = ta.w.dot(ta.v), B = ta.w.dot(tb.v) + tb.w.dot(ta.v), C = tb.w.dot(tb.v);
      double best_z = -1;
      Vec3 k = Vec3::Constant(kNaN), a = Vec3::Constant(kNaN);
      auto consider = [&](double alpha, double beta) {
        const Vec3 w = alpha * ta.w + beta * tb.w, v = alpha * ta.v + beta * tb.v;
        if (w.norm() == 0) return;
        const Vec3 dir = (w.z() < 0 ? -w : w).normalized();
        if (dir.z() > best_z) {
          best_z = dir.z();
          k = dir;
          a = w.cross(v) / w.squaredNorm();
        }
      };
      // With β = 1: Aα² + Bα + C = 0; and α = 1, β → 0 when A = 0.
      const double disc = B * B - 4 * A * C;
      if (std::abs(A) > 1e-300 && disc >= 0) {
        consider((-B + std::sqrt(disc)) / (2 * A), 1.0);
        consider((-B - std::sqrt(disc)) / (2 * A), 1.0);
      } else if (std::abs(A) <= 1e-300) {
        consider(1.0, 0.0);
        if (B != 0) consider(-C / B, 1.0);
      }
      const WheelPose w0 = i == L ? pl0 : pr0;
      const double side = rig.wheel(i).side;
      add(s + ".kingpin_inclination_deg", "°", "steering axis (zero-pitch screw of the knuckle) leaning inward at the top",
          deg(std::atan2(-side * k.y(), k.z())));
      add(s + ".caster_deg", "°", "steering axis leaning rearward at the top", deg(std::atan2(-k.x(), k.z())));
      const double u = (w0.contact.z() - a.z()) / k.z();  // the axis at the ground
      const Vec3 g = a + u * k;
      add(s + ".scrub_radius_m", "m", "contact centre (in the cambered wheel plane) outboard of the axis' ground point",
          side * (w0.contact.y() - g.y()));
      add(s + ".scrub_radius_at_wheel_centre_m", "m", "the wheel centre's ground projection outboard of the axis' ground point",
          side * (w0.center.y() - g.y()));
      add(s + ".mechanical_trail_m", "m", "the axis' ground point ahead of the contact centre", g.x() - w0.contact.x());
    }
  }
  // --- events -------------------------------------------------------------------------------
  if (want_parallel)
    rep.tables.push_back(sweep("parallel", "travel_m", o.travel, [&](double z, const std::string& what) { return rig.solve(z, z, 0.0, true, what); }));
  if (want_roll) {
    KcTable tab = sweep("roll", "roll_deg", o.roll_deg, [&](double phi, const std::string& what) { return roll_point(phi * kPi / 180, true, what); });
    tab.columns.push_back("roll_moment_N_m");
    const size_t fl = tab.index("left_wheel_force_N"), fr = tab.index("right_wheel_force_N");
    for (auto& row : tab.rows) row.push_back(0.5 * t * (row[fr] - row[fl]));
    rep.tables.push_back(std::move(tab));
  }
  if (want_steer) {
    const double rack = std::isfinite(o.rack) ? o.rack : 0.9 * rig.rack_limit();
    KcTable tab = sweep("steer", "rack_m", rack, [&](double x, const std::string& what) { return rig.solve(0, 0, x, true, what); });
    tab.columns.push_back("ackermann_pct");
    const size_t sl = tab.index("left_steer_deg"), sr = tab.index("right_steer_deg");
    for (auto& row : tab.rows) {
      const double dl = row[sl] * kPi / 180, dr = row[sr] * kPi / 180;
      // Inner and outer wheel of the turn; the inner angle Ackermann asks for at this outer angle.
      const double inner = std::abs(dl) > std::abs(dr) ? dl : dr, outer = std::abs(dl) > std::abs(dr) ? dr : dl;
      double pct = kNaN;
      if (std::abs(outer) > 1.0 * kPi / 180) {
        const double ideal = std::atan(rep.wheelbase / (rep.wheelbase / std::tan(std::abs(outer)) - t));
        pct = 100.0 * (std::abs(inner) - std::abs(outer)) / (ideal - std::abs(outer));
      }
      row.push_back(pct);
    }
    rep.tables.push_back(std::move(tab));
  }
  return rep;
}

}  // namespace loopsim
