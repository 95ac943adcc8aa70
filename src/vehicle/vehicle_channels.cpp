#include "vehicle/vehicle_channels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dynamics/constraints.hpp"
#include "vehicle/tires.hpp"
#include "vehicle/vehicle_control.hpp"
#include "model/state.hpp"

namespace loopsim {

namespace {
constexpr double kDeg = 180.0 / M_PI;
const char* kWheels[4] = {"fl", "fr", "rl", "rr"};
}  // namespace

const std::vector<std::string>& VehicleChannels::columns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c = {"t",           "roll_deg",  "yaw_rate_deg_s", "lateral_acceleration_m_s2", "lateral_acceleration_g",
                                  "sideslip_deg", "speed_m_s", "handwheel_deg",  "rack_m"};
    for (const char* w : kWheels)
      for (const char* q : {"fz_%s_n", "slip_angle_%s_deg", "fy_%s_n"}) {
        char buf[64];
        std::snprintf(buf, sizeof buf, q, w);
        c.push_back(buf);
      }
    // Appended after the lateral set (older readers index the columns above by position).
    for (const char* w : kWheels)
      for (const char* q : {"fx_%s_n", "slip_ratio_%s"}) {
        char buf[64];
        std::snprintf(buf, sizeof buf, q, w);
        c.push_back(buf);
      }
    return c;
  }();
  return cols;
}

VehicleChannels::VehicleChannels(Simulation& sim, const std::string& csv_path)
    : model_(sim.model()),
      scene_(sim.scene()),
      effects_(sim.effects()),
      dynamics_(sim.model(), sim.effects(),
                sim.scene().solver.linear) {
  const SourceLocation& at = scene_.outputs.where;
  chassis_ = make_chassis_ref(model_, scene_, at, "outputs.channels");
  if (!effects_.tires) throw InputError(at, "outputs.channels needs the 'tires' effect (the wheel channels come from it)");
  for (const char* w : kWheels) {
    const auto it = std::find_if(model_.tires.begin(), model_.tires.end(), [&](const Tire& t) { return t.name == w; });
    if (it == model_.tires.end())
      throw InputError(at, std::string("outputs.channels needs tyres named fl, fr, rl and rr; ") + model_.file + " has no tire '" + w + "'");
    tires_.push_back(static_cast<int>(it - model_.tires.begin()));
  }
  if (scene_.steering) {
    for (const auto& [t, deg] : scene_.steering->handwheel_deg) handwheel_.table.emplace_back(t, deg);
    for (const Driver& d : model_.drivers)
      if (d.name == scene_.steering->driver) rack_joint_ = d.joint;
  } else if (!model_.drivers.empty()) {
    rack_joint_ = model_.drivers.front().joint;
  }
  std::vector<char> active(model_.ncn(), 1);
  for (int r : sim.redundant_rows()) active[r] = 0;
  dynamics_.kkt().set_active_rows(active);
  if (!csv_path.empty()) {
    csv_ = std::make_unique<CsvFile>(csv_path);
    csv_->header(columns());
  }
}

std::vector<double> VehicleChannels::evaluate(double t, const VecX& q, const VecX& v, const VecX& z, const VecX* vdot) {
  if (vdot)
    vdot_ = *vdot;
  else
    dynamics_.accelerations(t, q, v, z, vdot_, lambda_);
  const int b = chassis_.body;
  const Mat3 R = body_pose(q, b).R * chassis_.X_BC.R;
  const Vec3 xh = chassis_heading(chassis_, q);
  const Vec3 yh = Vec3::UnitZ().cross(xh);
  const Vec3 V = v.segment<3>(6 * b);
  const Vec3 w = body_pose(q, b).R * v.segment<3>(6 * b + 3);
  const Vec3 a = vdot_.segment<3>(6 * b);
  const double g = std::max(scene_.gravity.norm(), 1e-12);
  std::vector<double> row = {t,
                             std::atan2(R(2, 1), R(2, 2)) * kDeg,
                             w.z() * kDeg,
                             a.dot(yh),
                             a.dot(yh) / g,
                             std::atan2(V.dot(yh), V.dot(xh)) * kDeg,
                             std::hypot(V.x(), V.y()),
                             handwheel_.at(t).value,
                             rack_joint_ >= 0 ? joint_coordinate(model_, rack_joint_, q, std::numeric_limits<double>::quiet_NaN())
                                              : std::numeric_limits<double>::quiet_NaN()};
  std::vector<TireContact> contacts;
  for (int k : tires_) {
    contacts.push_back(tire_contact(model_, *effects_.tires, k, q, v, tire_drive_force(effects_, k, q, v, z), &z));
    const TireContact& c = contacts.back();
    row.push_back(c.fz);
    row.push_back(c.alpha * kDeg);
    row.push_back(c.force.fy);
  }
  for (const TireContact& c : contacts) {
    row.push_back(c.force.fx);
    row.push_back(c.kappa);
  }
  return row;
}

void VehicleChannels::sample(double t, const VecX& q, const VecX& v, const VecX& z) {
  rows_.push_back(evaluate(t, q, v, z));
  if (csv_) csv_->row(rows_.back());
}

void VehicleChannels::sample_with_accelerations(double t, const VecX& q, const VecX& v, const VecX& z, const VecX& vdot) {
  rows_.push_back(evaluate(t, q, v, z, &vdot));
  if (csv_) csv_->row(rows_.back());
}

std::vector<double> VehicleChannels::column(const std::string& name) const {
  const auto& cols = columns();
  const size_t c = std::find(cols.begin(), cols.end(), name) - cols.begin();
  std::vector<double> out;
  if (c == cols.size()) return out;
  for (const auto& r : rows_) out.push_back(r[c]);
  return out;
}

}  // namespace loopsim
