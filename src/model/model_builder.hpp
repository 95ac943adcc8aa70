// build_model: validate a RobotSpec and freeze it into a Model (DESIGN.md §7.1 "build, then
// freeze"). Every problem with the input throws InputError at the element's line; degenerate but
// usable data (a singular inertia) is reported in `diagnostics` as a warning.
#pragma once

#include "common/error.hpp"
#include "model/model.hpp"
#include "model/spec.hpp"

namespace loopsim {

Model build_model(const RobotSpec& spec, Diagnostics& diagnostics);

// Mass properties of a set of rigid parts, combined exactly: total mass, COM, and the inertia
// about the COM, all in one common frame F. Exposed for tests.
struct MassProperties {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();          // in F
  Mat3 inertia = Mat3::Zero();      // about com, axes of F
};
struct MassPart {
  double mass;
  Vec3 com;                         // in F
  Mat3 R_FI;                        // axes of the part's inertia frame in F
  Mat3 inertia;                     // about the part's COM, in its inertia frame
};
MassProperties combine_mass_properties(const std::vector<MassPart>& parts);

}  // namespace loopsim
