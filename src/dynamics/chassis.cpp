#include "dynamics/chassis.hpp"

#include "model/state.hpp"

namespace loopsim {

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

}  // namespace loopsim
