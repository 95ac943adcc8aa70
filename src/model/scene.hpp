// Scene: what a scene file (YAML) asks for — the model, the effects to evaluate, initial state,
// loads, solver settings and outputs. Plain data beside the Model (DESIGN.md §1): the simulator
// is built from (Model, Scene); neither knows the other's file format.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/solver_settings.hpp"
#include "common/error.hpp"
#include "common/math.hpp"
#include "model/model_overrides.hpp"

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
  Method method = Method::Mlp;
  IntegratorKind integrator = IntegratorKind::Dopri5;
  LinearSolverKind linear = LinearSolverKind::Augmented;  // "kkt" (AMD-ordered) | "schur"
  double tolerance = 1e-8;             // integrator relative (and absolute) tolerance
  double step = 1e-3;                  // s: fixed step (rk4, implicit) or first step (dopri5, abm)
  double max_step = 0.0;               // s; 0 = no limit beyond the output interval
  double projection_tolerance = 1e-10; // on π of Eqs. 18 / 22
  int max_projection_iterations = 25;
  double baumgarte_alpha = 10.0;       // 1/s
  double baumgarte_beta = 10.0;        // 1/s
  SourceLocation where;
  SourceLocation step_where, max_step_where;  // the keys' lines (where until given)
};

// `vehicle`: what the vehicle effects and channels refer to.
struct VehicleSettings {
  std::string chassis;                 // link whose frame is the vehicle frame (ISO 8855: x forward, y left, z up)
  SourceLocation where;
};

// `tires`: the tyre force law for every <tire> of the model, and the road (the plane z = road_height).
struct TireSettings {
  std::string model = "fiala";         // linear | bilinear | fiala | pacejka | ua
  double road_height = 0.0;            // m, world z of the flat road
  bool relaxation = true;              // the UA tyres' lateral relaxation (false: the law takes α itself)
  // Total brake torque (t s, N m ≥ 0), linear between rows, on the spinning wheels (front axle
  // brake_front_share of it, the rest on the rear; split evenly left/right). Empty: no brakes.
  std::vector<std::pair<double, double>> brake_torque;
  double brake_front_share = 0.6;
  SourceLocation where;
};

// `steering`: a handwheel-angle profile driving a <driver> (the rack): rack travel
// = handwheel / ratio / linkage_gain, linkage_gain = mean road-wheel angle per rack travel.
struct SteeringSettings {
  std::string driver;                  // name of a <driver> of the model
  double ratio = 16.0;                 // handwheel : road-wheel angle
  double linkage_gain_deg_per_mm = 0.0;  // mean road-wheel angle per rack travel (°/mm), signed
  std::vector<std::pair<double, double>> handwheel_deg;  // (t s, handwheel °), linear between rows, held outside
  SourceLocation where;
};

// `drivers`: the prescribed motion f(t) of a model <driver> (q(joint) − f(t) = 0), with its rate ḟ
// and acceleration f̈ (the Φ_t and Φ_tt of Eqs. 21 and 23):
//  * table: (t, value) rows, linear between rows, held outside; ḟ jumps at a row (an impulse the
//    velocity projection applies), f̈ = 0 between rows;
//  * ramp: from `from` at t0 to `to` at t1 along a half cosine, f = from + (to − from)(1 − cos πs)/2,
//    s = (t − t0)/(t1 − t0): ḟ continuous, f̈ bounded (jumps at t0 and t1, where the step loop lands);
//  * sine: offset + amplitude·sin(2π·frequency·t + phase): smooth.
struct DriverSettings {
  enum class Kind { Table, Ramp, Sine } kind = Kind::Table;
  std::vector<std::pair<double, double>> table;
  double t0 = 0.0, t1 = 0.0, from = 0.0, to = 0.0;                   // ramp
  double amplitude = 0.0, frequency_hz = 0.0, phase_deg = 0.0, offset = 0.0;  // sine
  SourceLocation where;
};

// `speed_control`: a PI controller on the chassis's forward speed; its force acts along the
// heading at the driven tyres' contact points (on the chassis COM without tyres).
struct SpeedControlSettings {
  double speed = 0.0;                  // m/s
  double kp = 2.0;                     // 1/s: force per unit mass per unit speed error
  double ki = 1.0;                     // 1/s²
  std::vector<std::string> driven;     // tyre names
  SourceLocation where;
};

// `aero`: drag ½ ρ c_d A |u| u against the chassis velocity, at the chassis COM.
struct AeroSettings {
  double cd_area = 0.0;                // m² (c_d · A)
  double density = 1.2;                // kg/m³
  SourceLocation where;
};

// `equilibrium`: a static solve before t = 0 (chassis x, y and yaw held; drivers at f(0)).
struct EquilibriumSettings {
  bool enabled = false;
  double tolerance = 1e-6;             // on the largest residual force (N or N·m) per unit weight... see equilibrium.hpp
  int max_iterations = 50;
  SourceLocation where;
};

// `reference`: what the run's outputs are compared with (loopsim run reports the error in
// summary.json; loopsim sweep draws the work-precision diagram from it). Either published or
// closed-form values written inline (`values`: rows [t, c1, c2, ...]) or a CSV file (`file`,
// relative to the scene; a header row "t,<columns>..."). The error is the largest absolute
// difference over the reference rows and columns, the run's output interpolated linearly in t.
struct ReferenceSettings {
  std::string output;                  // the run's CSV: bodies | joints | points | channels
  std::vector<std::string> columns;    // compared columns of that CSV
  std::vector<std::vector<double>> values;  // inline rows [t, c1, ...]
  std::string file;                    // or a CSV file (absolute path after parsing)
  std::string source;                  // where the numbers come from (kept in the reports)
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
  bool channels = false;               // channels.csv (vehicle: needs `vehicle.chassis`)
  bool all_reactions = false;          // reactions: all
  std::vector<std::string> reactions;  // or a list of joint/loop names: reactions.csv
  SourceLocation where;
  SourceLocation every_where;          // the key's line (where until given)
};

// `render`: frames of the run (render/frame_settings.hpp turns these into the renderer's options
// and camera). Every value is checked where the scene is read, at its key's line.
//
//   render:
//     enabled: true
//     fps: 30                      # frames per second of simulated time (own clock)
//     width: 640                   # 16 .. 8192 pixels
//     height: 480
//     camera: {mode: fixed, position: [4, -4, 3], target: [0, 0, 0], fov: 45}   # without position and
//     #  target: framing the model's bounding box in the first frame, seen from (4, -4, 3)
//     #  mode: follow, link: chassis, offset: [-6, -3, 2.5]   eye = link origin + offset (world axes),
//     #                                                       looking at the link origin
//     #  mode: orbit, target: [0, 0, 0], radius: 5, height: 2, period: 10   (s per revolution)
//     overlay: {time: true, channel: crank_pivot.qd}   # a joints.csv column, drawn in a corner
//     shadows: true
//     level_of_detail: true        # simplified meshes where the difference is below half a pixel
//     ground: true                 # checker ground plane at z = ground_height
//     ground_height: 0.0
//     samples: 1                   # MSAA samples
//     compression: 1               # deflate level of the PNG frames, 0 .. 9
//     up: [0, 0, 1]                # world up for the camera
// Nested maps and dotted keys (camera.fov: 40) are the same setting.
struct RenderSettings {
  enum class CameraMode { Fixed, Follow, Orbit };
  bool enabled = false;
  double fps = 30.0;
  int width = 640, height = 480;
  CameraMode camera_mode = CameraMode::Fixed;
  std::optional<Vec3> camera_position, camera_target;
  double fov_deg = 45.0;               // vertical field of view
  Vec3 up = Vec3::UnitZ();
  std::string follow_link;             // camera.link
  Vec3 follow_offset{-4.0, -4.0, 2.5}; // camera.offset
  double orbit_radius = 5.0, orbit_height = 2.0, orbit_period = 10.0;
  bool overlay_time = true;
  std::string overlay_channel;         // "<joint>.q" or "<joint>.qd"
  bool shadows = true, level_of_detail = true, ground = true;
  double ground_height = 0.0;
  int samples = 1;
  int compression = 1;
  SourceLocation where;
};

// `limits`: what a scene may imply before it runs, so that values that can never finish
// (solver.step: 1e-300, outputs.every: 1e-300, render.fps: 1e9) are refused up front. Raise them
// (--set limits.max_steps=1e10) for a run that really needs more.
struct LimitSettings {
  double max_steps = 1e8;              // fixed steps: duration / solver.step (rk4, implicit), or / solver.max_step
  double max_rows = 1e7;               // rows per CSV: duration / outputs.every + 1
  double max_frames = 1e5;             // frames: duration · render.fps + 1
  SourceLocation where;
};

struct Scene {
  std::string file;                    // the scene file as given
  std::string name;                    // its stem: out/<name> is the default output folder
  std::string model;                   // model path, resolved relative to the scene file
  SourceLocation model_where;
  std::string loops;                   // an Extended URDF loop sidecar (resolved like model), or empty
  bool floating_base = false;          // base: floating (the root link free) | fixed (welded, default)
  double duration = 1.0;               // s
  Vec3 gravity{0.0, 0.0, -9.81};       // m/s², world
  std::map<std::string, JointInitial> initial;
  std::vector<std::string> hold;
  SourceLocation hold_where;
  std::optional<Vec3> initial_velocity;  // initial.velocity: every body's world velocity (m/s), then joint rates
  SourceLocation initial_velocity_where;
  std::optional<std::vector<std::string>> effects;  // nullopt: every effect of the model + gravity
  SourceLocation effects_where;
  std::vector<LoadSpec> loads;
  VehicleSettings vehicle;
  TireSettings tires;
  std::optional<SteeringSettings> steering;
  std::map<std::string, DriverSettings> drivers;  // by the model's <driver> name
  std::optional<SpeedControlSettings> speed_control;
  std::optional<AeroSettings> aero;
  EquilibriumSettings equilibrium;
  std::optional<ReferenceSettings> reference;
  SolverSettings solver;
  OutputSettings outputs;
  RenderSettings render;
  LimitSettings limits;
  std::vector<ModelOverride> model_overrides;  // model_overrides block and --set model_overrides.*, in order
};

}  // namespace loopsim
