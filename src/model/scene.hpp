// Scene: what a scene file (YAML) asks for — the model, the effects to evaluate, initial state,
// loads, solver settings and outputs. Plain data beside the Model (DESIGN.md §1): the simulator
// is built from (Model, Scene); neither knows the other's file format.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "common/math.hpp"

namespace loopsim {

struct JointInitial {
  std::optional<double> position;  // rad or m
  std::optional<double> velocity;  // rad/s or m/s
  SourceLocation where;
};

// A joint effort (N·m about a revolute axis, N along a prismatic axis): constant, or a table
// [[t0, e0], [t1, e1], ...] interpolated linearly and held constant outside its range.
struct LoadSpec {
  std::string joint;
  std::optional<double> effort;
  std::vector<std::pair<double, double>> table;
  SourceLocation where;
};

struct SolverSettings {
  std::string method = "mlp";          // mlp | lp | baumgarte | none
  std::string integrator = "dopri5";   // rk4 | dopri5 | abm | implicit
  std::string linear = "kkt";          // kkt (augmented, AMD-ordered) | schur
  double tolerance = 1e-8;             // integrator relative (and absolute) tolerance
  double step = 1e-3;                  // s: fixed step (rk4, implicit) or first step (dopri5, abm)
  double max_step = 0.0;               // s; 0 = no limit beyond the output interval
  double projection_tolerance = 1e-10; // on π of Eqs. 18 / 22
  int max_projection_iterations = 25;
  // A projection whose π stops decreasing (rounding, or a near-singular pose where Φ_q barely
  // controls a direction) within this factor of the tolerance is accepted and counted in
  // projection_stalls; beyond it the run fails. 0: never accept.
  double projection_stall_factor = 100.0;
  double baumgarte_alpha = 10.0;       // 1/s
  double baumgarte_beta = 10.0;        // 1/s
  SourceLocation where;
};

struct PointOutput {
  std::string name;
  std::string link;
  Vec3 xyz = Vec3::Zero();             // in the link frame
  SourceLocation where;
};

struct OutputSettings {
  double every = 0.01;                 // s between output rows
  bool all_bodies = false;             // bodies: all
  std::vector<std::string> bodies;     // or a list of link names
  bool all_joints = false;             // joints: all
  std::vector<std::string> joints;     // or a list of joint/loop names
  std::vector<PointOutput> points;
  SourceLocation where;
};

struct RenderSettings {
  bool enabled = false;
  std::map<std::string, std::string> values;  // other keys, kept as text for the renderer
  SourceLocation where;
};

struct Scene {
  std::string file;                    // the scene file as given
  std::string name;                    // its stem: out/<name> is the default output folder
  std::string model;                   // model path, resolved relative to the scene file
  SourceLocation model_where;
  double duration = 1.0;               // s
  Vec3 gravity{0.0, 0.0, -9.81};       // m/s², world
  std::map<std::string, JointInitial> initial;
  std::vector<std::string> hold;
  SourceLocation hold_where;
  std::optional<std::vector<std::string>> effects;  // nullopt: every effect of the model + gravity
  SourceLocation effects_where;
  std::vector<LoadSpec> loads;
  SolverSettings solver;
  OutputSettings outputs;
  RenderSettings render;
};

}  // namespace loopsim
