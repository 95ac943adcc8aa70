// The vehicle frame a scene names (`vehicle: {chassis: LINK}`): the body carrying that link and
// the link's frame in it. Speed control, drag, the vehicle channels and the static equilibrium
// (which holds the chassis's x, y and yaw) refer to it.
#pragma once

#include <string>

#include "model/model.hpp"
#include "model/scene.hpp"

namespace loopsim {

struct ChassisRef {
  int body = kGround;
  Transform X_BC;                    // chassis link frame in its body's frame
};
// The scene's vehicle.chassis; throws InputError at `needed_by` when it is missing or unknown.
ChassisRef make_chassis_ref(const Model& model, const Scene& scene, const SourceLocation& needed_by, const std::string& what);

// Unit heading (chassis x projected on the road plane) and the forward speed of the chassis COM.
Vec3 chassis_heading(const ChassisRef& c, const VecX& q);
double chassis_forward_speed(const ChassisRef& c, const VecX& q, const VecX& v);

}  // namespace loopsim
