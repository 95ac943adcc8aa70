#include "dynamics/tires.hpp"

#include <cmath>

#include "dynamics/body_points.hpp"

namespace loopsim {

namespace {

constexpr double kMinSpeed = 0.1;  // m/s: the slip angle's denominator near rest, and the rolling-resistance sign blend

double group_value(const Tire& tire, const std::string& group, const std::string& key, bool required, double fallback,
                   const std::string& why) {
  const auto g = tire.groups.find(group);
  if (g != tire.groups.end()) {
    const auto v = g->second.find(key);
    if (v != g->second.end()) return v->second;
  }
  if (required)
    throw InputError(tire.where, "tire '" + tire.name + "' needs <" + group + " " + key + "=\"...\"/>" + why);
  return fallback;
}

}  // namespace

TireSet make_tire_set(const Model& model, const TireSettings& settings) {
  TireSet set;
  const auto law = tire_model_from_string(settings.model);
  if (!law) throw InputError(settings.where, "unknown tyre model '" + settings.model + "'");
  set.law = *law;
  set.road_height = settings.road_height;
  const std::string for_law = " for the " + settings.model + " tyre model";
  for (const Tire& t : model.tires) {
    TireUnit u;
    u.vertical_stiffness = group_value(t, "vertical", "stiffness", true, 0, "");
    u.vertical_damping = group_value(t, "vertical", "damping", false, 0, "");
    u.rolling_resistance = group_value(t, "rolling_resistance", "coefficient", false, 0, "");
    if (!(u.vertical_stiffness > 0) || !(u.vertical_damping >= 0) || !(u.rolling_resistance >= 0))
      throw InputError(t.where, "tire '" + t.name + "' needs vertical stiffness > 0, damping >= 0 and rolling_resistance >= 0");
    TireParams& p = u.params;
    p.width = t.width;
    const bool needs_cornering = set.law != TireModel::Pacejka;
    p.nominal_load = group_value(t, "cornering", "nominal_load", needs_cornering, 0, for_law);
    p.c1 = group_value(t, "cornering", "c1", needs_cornering, 0, for_law);
    p.c2 = group_value(t, "cornering", "c2", needs_cornering, 0, for_law);
    if (needs_cornering && (!(p.nominal_load > 0) || !(p.c1 > 0) || !(p.c2 > 0)))
      throw InputError(t.group_where.count("cornering") ? t.group_where.at("cornering") : t.where,
                       "tire '" + t.name + "' needs <cornering> nominal_load, c1 and c2 > 0");
    if (set.law == TireModel::Bilinear) {
      p.mu = group_value(t, "bilinear", "mu", true, 0, for_law);
      p.alpha1 = group_value(t, "bilinear", "alpha1", false, 0, "");
      p.slope2 = group_value(t, "bilinear", "slope2", false, 0, "");
      if (!(p.mu > 0) || !(p.alpha1 >= 0))
        throw InputError(t.where, "tire '" + t.name + "' needs <bilinear> mu > 0 and alpha1 >= 0");
    }
    if (set.law == TireModel::Fiala) {
      p.umax = group_value(t, "fiala", "umax", true, 0, for_law);
      p.umin = group_value(t, "fiala", "umin", true, 0, for_law);
      p.cslip = group_value(t, "fiala", "cslip", false, 0, "");
      if (!(p.umax > 0) || !(p.umin > 0) || p.umin > p.umax)
        throw InputError(t.where, "tire '" + t.name + "' needs <fiala> 0 < umin <= umax");
    }
    if (set.law == TireModel::Pacejka) {
      p.has_pacejka = true;
      const char* keys[] = {"fz0", "pcy1", "pdy1", "pdy2", "pey1", "pey2", "pky1", "pky2"};
      double* slots[] = {&p.fz0, &p.pcy1, &p.pdy1, &p.pdy2, &p.pey1, &p.pey2, &p.pky1, &p.pky2};
      for (int k = 0; k < 8; ++k) *slots[k] = group_value(t, "pacejka", keys[k], true, 0, for_law);
      if (!(p.fz0 > 0) || !(p.pcy1 > 0) || p.pky2 == 0)
        throw InputError(t.where, "tire '" + t.name + "' needs <pacejka> fz0 > 0, pcy1 > 0 and pky2 != 0");
    }
    set.units.push_back(u);
  }
  return set;
}

TireContact tire_contact(const Model& model, const TireSet& set, int k, const VecX& q, const VecX& v, double drive) {
  const Tire& tire = model.tires[k];
  const TireUnit& unit = set.units[k];
  TireContact c;
  const Transform X = body_pose(q, tire.body);
  const Vec3 C = X * tire.center;
  const Vec3 a = X.R * tire.axis;
  const Vec3 n = Vec3::UnitZ();
  Vec3 down = -(n - n.dot(a) * a);
  const double dn = down.norm();
  if (dn < 1e-9) return c;  // wheel lying flat: no rolling contact
  down /= dn;
  const double h = C.z() - set.road_height;
  const double dz = -down.z();  // |d_z| > 0
  c.deflection = tire.radius * dz - h;
  if (c.deflection <= 0.0 || h <= 0.0) return c;
  c.point = C + down * (h / dz);
  c.n = n;
  c.e_x = a.cross(n).normalized();
  c.e_y = n.cross(c.e_x);
  const Vec3 w = X.R * v.segment<3>(6 * tire.body + 3);
  const Vec3 rdot = v.segment<3>(6 * tire.body);
  const Vec3 Vp = rdot + w.cross(c.point - X.p);
  const Vec3 Vc = rdot + w.cross(C - X.p);
  c.vx = Vp.dot(c.e_x);
  const double vy = Vp.dot(c.e_y);
  c.alpha = std::atan(vy / std::max(std::abs(c.vx), kMinSpeed));
  c.fz = std::max(0.0, unit.vertical_stiffness * c.deflection - unit.vertical_damping * Vc.dot(n));
  c.in_contact = true;
  c.force = tire_force(set.law, unit.params, c.fz, c.alpha, 0.0);
  c.force.fx += -unit.rolling_resistance * c.fz * std::tanh(c.vx / kMinSpeed) + drive;
  return c;
}

void add_tire_forces(const Model& model, const TireSet& set, const VecX& q, const VecX& v, double drive,
                     const std::vector<char>& driven, VecX& Q) {
  for (int k = 0; k < static_cast<int>(model.tires.size()); ++k) {
    const TireContact c = tire_contact(model, set, k, q, v, !driven.empty() && driven[k] ? drive : 0.0);
    if (!c.in_contact) continue;
    const Vec3 F = c.force.fx * c.e_x + c.force.fy * c.e_y + c.fz * c.n;
    add_world_force(q, Q, model.tires[k].body, c.point, F, c.force.mz * c.n);
  }
}

double tire_potential(const Model& model, const TireSet& set, const VecX& q) {
  double V = 0.0;
  const VecX v0 = VecX::Zero(model.ngc());
  for (int k = 0; k < static_cast<int>(model.tires.size()); ++k) {
    const TireContact c = tire_contact(model, set, k, q, v0, 0.0);
    if (c.in_contact) V += 0.5 * set.units[k].vertical_stiffness * c.deflection * c.deflection;
  }
  return V;
}

}  // namespace loopsim
