// RobotSpec: what a model file says, in the file's own terms (links, joints and loop closures
// between link frames), before any validation of the physics. The URDF parser fills it; the
// ModelBuilder (model_builder.hpp) checks it and turns it into the immutable Cartesian Model.
// Keeping this plain record between the two means the parser knows nothing of bodies or
// constraint rows, and other front ends (a scene that adds a driver, a test) can build models too.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/curve.hpp"
#include "common/error.hpp"
#include "common/math.hpp"
#include "model/joint_type.hpp"
#include "model/model_element.hpp"

namespace loopsim {

struct InertialSpec {
  Transform X_LI;                  // inertial (COM) frame in the link frame
  double mass = 0.0;               // kg
  Mat3 inertia = Mat3::Zero();     // kg·m², about the COM, in the inertial frame
  SourceLocation where;
};

struct GeometrySpec {
  enum class Kind { Box, Cylinder, Sphere, Mesh };
  Kind kind = Kind::Box;
  Vec3 size = Vec3::Zero();        // box edge lengths (m)
  double radius = 0.0;             // cylinder, sphere (m)
  double length = 0.0;             // cylinder, along its z axis (m)
  std::string mesh_uri;            // as written in the file
  std::string mesh_path;           // resolved absolute path of an existing file
  Vec3 scale = Vec3::Ones();       // mesh scale
};

struct MaterialSpec {
  std::string name;
  Eigen::Vector4d rgba{0.7, 0.7, 0.7, 1.0};
  bool has_color = false;
  std::string texture;
};

struct VisualSpec {
  std::string name;
  Transform X_LV;                  // visual frame in the link frame
  GeometrySpec geometry;
  MaterialSpec material;
};

struct LinkSpec {
  std::string name;
  SourceLocation where;
  std::optional<InertialSpec> inertial;
  std::vector<VisualSpec> visuals;
  std::vector<VisualSpec> collisions;  // kept for later use (contact), not simulated
};

struct JointLimitsSpec {
  double lower = 0.0, upper = 0.0;   // rad or m
  double effort = 0.0, velocity = 0.0;
};

// A tree joint (<joint>) or a loop closure (<loop> and the other spellings). Both are the same
// record: a joint frame J fixed in the parent/predecessor link (X_PJ) and the frame fixed in the
// child/successor link that coincides with J when the joint displacement is zero (X_CJ; identity
// for tree joints, whose child frame is the joint frame). The type says which relative motion of
// the two frames is allowed, about/along `axis` (a unit vector in J).
struct JointSpec {
  std::string name;
  SourceLocation where;
  JointType type = JointType::Fixed;
  bool is_loop = false;
  std::string spelling;             // element that declared it: joint, loop, loop_joint, ...
  std::string parent;               // parent (tree) or predecessor (loop) link
  std::string child;                // child (tree) or successor (loop) link
  Transform X_PJ;
  Transform X_CJ;
  Vec3 axis = Vec3::UnitX();
  std::optional<Vec3> axis2;        // universal joints: second axis, fixed in the child/successor
  double length = 0.0;              // distance constraints (m)
  std::optional<JointLimitsSpec> limits;
  double damping = 0.0, friction = 0.0;
  std::optional<bool> independent;  // URDF+ hint for the choice of independent coordinates
};

// One row relating two joint coordinates: q_follower = ratio · q_leader + offset.
// From <mimic> (on the follower joint) or URDF+ <coupling> (leader = the predecessor link's parent
// joint, follower = the successor link's parent joint).
struct CouplingSpec {
  std::string name;
  SourceLocation where;
  std::string spelling;             // mimic or coupling
  std::string leader_joint;         // names of tree joints (mimic)
  std::string follower_joint;
  std::string leader_link;          // or links whose parent joints are meant (coupling)
  std::string follower_link;
  double ratio = 1.0;
  double offset = 0.0;
};

// A spring-damper between two link points (URDF extension element <spring_damper>): tension
// F = stiffness·(ℓ − free_length) + damping·ℓ̇ along the line joining the points.
struct SpringDamperSpec {
  std::string name;
  SourceLocation where;
  std::string predecessor, successor;  // links
  Vec3 p_P = Vec3::Zero(), p_S = Vec3::Zero();  // attachment points in the link frames
  double stiffness = 0.0;    // N/m
  double damping = 0.0;      // N·s/m
  double degressivity = 0.0; // s/m: damping force c·ℓ̇ / (1 + degressivity·|ℓ̇|) (0: linear)
  double free_length = 0.0;  // m
  // <force_deflection>: the spring's tension against its extension ℓ − free_length (N, m),
  // replacing `stiffness`; <force_velocity>: the damper's tension against ℓ̇ (N, m/s), replacing
  // `damping` and `damping_degressivity`. Polynomial or table (model/curve.hpp).
  Curve spring_law, damper_law;
};

// A linear end stop between two link points (<bump_stop>): no force while min_length ≤ ℓ ≤
// max_length, a compressive force stiffness·(min_length − ℓ) below, a tensile one above.
struct BumpStopSpec {
  std::string name;
  SourceLocation where;
  std::string predecessor, successor;
  Vec3 p_P = Vec3::Zero(), p_S = Vec3::Zero();
  double stiffness = 0.0, min_length = 0.0, max_length = 0.0;
  // <force_deflection end="compression|extension|both">: the force (≥ 0, resisting) against the
  // penetration beyond min_length (compression) or max_length (extension), in place of stiffness
  // at that end.
  Curve compression_law, extension_law;
};

// An anti-roll bar as a force element (<antiroll_bar>): with h the height of a point along the
// frame link's z axis, relative to its height in the file's zero pose, a force pair
// F = stiffness·(h_left − h_right) pushes the left point down and the right point up along that
// axis, the reactions acting on the frame link (potential ½·stiffness·(h_left − h_right)²).
struct AntiRollBarSpec {
  std::string name;
  SourceLocation where;
  std::string frame, left, right;  // links
  Vec3 p_L = Vec3::Zero(), p_R = Vec3::Zero();  // in the left / right link frames
  double stiffness = 0.0;          // N/m
};

// A tyre on a flat road (<tire>): a disc of `radius` about `axis` through `center` (both in the
// link frame). Its model parameters are kept as written, one group per child element
// (<vertical stiffness damping>, <cornering nominal_load c1 c2>, <fiala ...>, ...); the tyre
// effect reads and checks them, so this layer knows no tyre model.
struct TireSpec {
  std::string name;
  SourceLocation where;
  std::string link;
  Vec3 center = Vec3::Zero();
  Vec3 axis = Vec3::UnitY();
  double radius = 0.0, width = 0.0;  // m
  std::map<std::string, std::map<std::string, double>> groups;
  std::map<std::string, SourceLocation> group_where;
};

// A rheonomic driver (<driver joint>): one row q_joint − f(t) = 0 on a joint with a scalar
// coordinate; the scene gives f (the steering effect), else f holds the joint at zero.
struct DriverSpec {
  std::string name;
  SourceLocation where;
  std::string joint;
};

struct RobotSpec {
  std::string name;
  std::string file;
  std::vector<LinkSpec> links;
  std::vector<JointSpec> joints;    // tree joints, in file order
  std::vector<JointSpec> loops;     // loop closures, in file order
  std::vector<CouplingSpec> couplings;
  std::vector<SpringDamperSpec> spring_dampers;
  std::vector<BumpStopSpec> bump_stops;
  std::vector<AntiRollBarSpec> antiroll_bars;
  std::vector<TireSpec> tires;
  std::vector<DriverSpec> drivers;
  std::vector<ModelElementSpec> elements;  // read by their kinds (model_element.hpp), in file order
};

}  // namespace loopsim
