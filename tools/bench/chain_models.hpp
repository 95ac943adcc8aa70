// Generated mechanisms for the solver benchmarks (bench_solver.cpp) and the tests that check the
// KKT factorizations on the same models (tests/solver/test_kkt_block.cpp): slender bars and
// revolute joints, and the chain of N four-bars.
#pragma once

#include <string>

#include "model/model_builder.hpp"

namespace loopsim::chain_models {

// A slender bar of 1 m along y (its inertia), centre of mass at `com` in the link frame.
inline LinkSpec bar(const std::string& name, const Vec3& com, double mass = 1.0) {
  LinkSpec l;
  l.name = name;
  InertialSpec in;
  in.X_LI.p = com;
  in.mass = mass;
  in.inertia = Vec3(mass / 12.0, 1e-4, mass / 12.0).asDiagonal();
  l.inertial = in;
  return l;
}

// A revolute joint about z at `at` in the parent's frame.
inline JointSpec revolute(const std::string& name, const std::string& parent, const std::string& child, const Vec3& at) {
  JointSpec j;
  j.name = name;
  j.type = JointType::Revolute;
  j.parent = parent;
  j.child = child;
  j.X_PJ.p = at;
  j.axis = Vec3::UnitZ();
  return j;
}

// The N four-bar chain: N + 1 vertical cranks of 1 m on ground pivots 1 m apart, N horizontal
// couplers; coupler k hangs from crank k's tip and closes on crank k+1's tip with a revolute loop.
// 2N + 1 bodies, one DOF, three redundant rows per loop (planar, written in 3D).
inline Model four_bar_chain(int n) {
  RobotSpec spec;
  spec.name = "four_bar_chain";
  spec.file = "generated";
  spec.links.push_back(LinkSpec{"ground", {}, {}, {}, {}});
  for (int k = 0; k <= n; ++k) {
    spec.links.push_back(bar("crank" + std::to_string(k), Vec3(0, 0.5, 0)));
    spec.joints.push_back(revolute("pivot" + std::to_string(k), "ground", "crank" + std::to_string(k), Vec3(k, 0, 0)));
  }
  for (int k = 0; k < n; ++k) {
    LinkSpec c = bar("coupler" + std::to_string(k), Vec3(0.5, 0, 0));
    c.inertial->inertia = Vec3(1e-4, 1.0 / 12.0, 1.0 / 12.0).asDiagonal();
    spec.links.push_back(c);
    spec.joints.push_back(revolute("hang" + std::to_string(k), "crank" + std::to_string(k), "coupler" + std::to_string(k), Vec3(0, 1, 0)));
    JointSpec loop = revolute("close" + std::to_string(k), "coupler" + std::to_string(k), "crank" + std::to_string(k + 1), Vec3(1, 0, 0));
    loop.is_loop = true;
    loop.X_CJ.p = Vec3(0, 1, 0);
    spec.loops.push_back(loop);
  }
  Diagnostics d;
  return build_model(spec, d);
}

}  // namespace loopsim::chain_models
