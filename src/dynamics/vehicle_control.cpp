#include "dynamics/vehicle_control.hpp"

#include <algorithm>
#include <cmath>

#include "model/state.hpp"

namespace loopsim {

DriverMotion DriverProfile::at(double t) const {
  DriverMotion m;
  if (table.empty()) return m;
  if (t <= table.front().first) {
    m.value = table.front().second;
    return m;
  }
  if (t >= table.back().first) {
    m.value = table.back().second;
    return m;
  }
  const auto hi = std::upper_bound(table.begin(), table.end(), t, [](double x, const auto& row) { return x < row.first; });
  const auto lo = hi - 1;
  m.rate = (hi->second - lo->second) / (hi->first - lo->first);
  m.value = lo->second + (t - lo->first) * m.rate;
  return m;
}

std::vector<DriverProfile> make_driver_profiles(const Model& model, const Scene& scene, bool steering) {
  std::vector<DriverProfile> out(model.drivers.size());
  if (!steering) return out;
  const SteeringSettings& st = *scene.steering;
  const auto it = std::find_if(model.drivers.begin(), model.drivers.end(), [&](const Driver& d) { return d.name == st.driver; });
  if (it == model.drivers.end())
  {
    std::string names;
    for (const Driver& d : model.drivers) names += (names.empty() ? "" : ", ") + d.name;
    throw InputError(st.where, "steering names unknown driver '" + st.driver + "' (the model's <driver> elements: " +
                                   (names.empty() ? std::string("none") : names) + ")");
  }
  DriverProfile& p = out[it - model.drivers.begin()];
  // rack (m) = δ_H (°) / ratio / g (°/mm) / 1000
  const double scale = 1.0 / (st.ratio * st.linkage_gain_deg_per_mm * 1000.0);
  for (const auto& [t, deg] : st.handwheel_deg) p.table.emplace_back(t, deg * scale);
  return out;
}

ChassisRef make_chassis_ref(const Model& model, const Scene& scene, const SourceLocation& needed_by, const std::string& what) {
  if (scene.vehicle.chassis.empty())
    throw InputError(needed_by, what + " needs 'vehicle: {chassis: LINK}' in the scene (the link of the vehicle frame)");
  const int l = model.find_link(scene.vehicle.chassis);
  if (l < 0) throw InputError(scene.vehicle.where, "vehicle.chassis names unknown link '" + scene.vehicle.chassis + "'");
  if (model.links[l].body == kGround)
    throw InputError(scene.vehicle.where, "vehicle.chassis '" + scene.vehicle.chassis + "' is welded to the ground");
  return {model.links[l].body, model.links[l].X_BL};
}

Vec3 chassis_heading(const ChassisRef& c, const VecX& q) {
  const Vec3 x = body_pose(q, c.body).R * c.X_BC.R.col(0);
  const Vec3 h(x.x(), x.y(), 0.0);
  return h.norm() > 1e-12 ? Vec3(h / h.norm()) : Vec3::UnitX();
}

double chassis_forward_speed(const ChassisRef& c, const VecX& q, const VecX& v) {
  return chassis_heading(c, q).dot(v.segment<3>(6 * c.body));
}

double SpeedController::error(const VecX& q, const VecX& v) const { return speed - chassis_forward_speed(chassis, q, v); }

double SpeedController::force(const VecX& q, const VecX& v, double z) const {
  return total_mass * (kp * error(q, v) + ki * z);
}

}  // namespace loopsim
