// Model: the immutable Cartesian description of a mechanism (DESIGN.md §2-3).
//
//  * One Body per group of links welded together by fixed joints, with its frame at the group's
//    centre of mass. Position coordinates of body i: r_i (world position of the COM) and a unit
//    quaternion p_i; velocity coordinates ṙ_i and the body-frame angular velocity ω'_i. So there are
//    6 generalized coordinates per body (ngc = 6·nb) and M_i = diag(m_i·I₃, J'_i) is constant.
//  * The ground is every link welded to the root link; it has no coordinates (body index -1).
//  * Every moving joint, loop closure and coupling becomes constraint rows Φ(q) = 0 made of a few
//    primitives (point coincidence, dot-1, dot-2, distance, joint-coordinate relation), each of
//    which touches at most four bodies (two for every joint; couplings relate two joints).
//
// A Model is built and validated once by build_model() (model_builder.hpp); every algorithm takes
// it by const reference.
#pragma once

#include <array>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/error.hpp"
#include "common/math.hpp"
#include "model/joint_type.hpp"
#include "model/spec.hpp"

namespace loopsim {

constexpr int kGround = -1;

struct Body {
  std::string name;                 // name of the link whose frame the body carries (top of its weld group)
  double mass = 0.0;                // kg
  Mat3 inertia = Mat3::Zero();      // J' (kg·m²), about the COM, in body axes
  std::vector<int> links;           // links welded into this body
};

struct Link {
  std::string name;
  SourceLocation where;
  int body = kGround;               // owning body, or kGround
  Transform X_BL;                   // link frame in its body frame (in the world frame for ground links)
  int parent_joint = -1;            // tree joint whose child this link is (-1 for the root)
  std::vector<VisualSpec> visuals;  // visual frames relative to the link frame
  std::vector<VisualSpec> collisions;
};

// A moving tree joint or a loop closure between two bodies.
struct Joint {
  std::string name;
  SourceLocation where;
  JointType type = JointType::Fixed;
  bool is_loop = false;
  std::string spelling;
  int parent_link = -1, child_link = -1;  // predecessor / successor for loops
  int body_p = kGround, body_s = kGround; // bodies of those links
  Transform X_PJ;                   // joint frame in body_p's frame (world for ground)
  Transform X_SJ;                   // the successor's matching frame in body_s's frame
  Vec3 axis = Vec3::UnitX();        // unit, in the joint frame
  Vec3 axis2 = Vec3::Zero();        // universal only: second axis, in the successor's frame X_SJ
  double length = 0.0;              // distance only
  std::optional<JointLimitsSpec> limits;
  double damping = 0.0, friction = 0.0;
  int first_row = 0, rows = 0;      // its rows in Φ
};

// Joint-coordinate relation q_follower - ratio·q_leader - offset = 0 (mimic, coupling).
struct Coupling {
  std::string name;
  SourceLocation where;
  std::string spelling;
  int leader = -1, follower = -1;   // indices into Model::joints (tree joints with a scalar coordinate)
  double ratio = 1.0, offset = 0.0;
  int row = 0;
};

// A spring-damper between two body points (model element; acts through the springs/dampers effects).
struct SpringDamper {
  std::string name;
  SourceLocation where;
  int body_i = kGround, body_j = kGround;
  Vec3 s_i = Vec3::Zero(), s_j = Vec3::Zero();  // attachment points in the body frames
  double stiffness = 0.0, damping = 0.0, free_length = 0.0;
  double degressivity = 0.0;        // s/m (0: linear damping)
  Curve spring_law, damper_law;     // when set: tension(extension), tension(rate) (spec.hpp)
};

// An end stop between two body points (bumpstops effect): linear, or a law per end.
struct BumpStop {
  std::string name;
  SourceLocation where;
  int body_i = kGround, body_j = kGround;
  Vec3 s_i = Vec3::Zero(), s_j = Vec3::Zero();
  double stiffness = 0.0, min_length = 0.0, max_length = 0.0;
  Curve compression_law, extension_law;  // when set: force(penetration) at that end (spec.hpp)
};

// An anti-roll bar force pair (antiroll effect); heights along the frame body's axis `up`.
struct AntiRollBar {
  std::string name;
  SourceLocation where;
  int frame = kGround, left = kGround, right = kGround;   // bodies
  Vec3 up = Vec3::UnitZ();          // the frame link's z axis, in the frame body's axes
  Vec3 o = Vec3::Zero();            // the frame link's origin, in the frame body's frame
  Vec3 s_L = Vec3::Zero(), s_R = Vec3::Zero();  // points in the left / right body frames
  double stiffness = 0.0;           // N/m
};

// A tyre (tires effect): the wheel disc in its body's frame, and the parameter groups as written.
struct Tire {
  std::string name;
  SourceLocation where;
  int body = kGround;
  std::string link;
  Vec3 center = Vec3::Zero();       // wheel centre, body frame
  Vec3 axis = Vec3::UnitY();        // unit spin axis, body axes
  double radius = 0.0, width = 0.0;
  std::map<std::string, std::map<std::string, double>> groups;
  std::map<std::string, SourceLocation> group_where;
};

// A rheonomic driver row q(joint) − f(t) = 0 (DESIGN.md §3); f comes from the scene.
struct Driver {
  std::string name;
  SourceLocation where;
  int joint = -1;                   // index into Model::joints (scalar coordinate)
  int row = 0;
};

// A weld of a fixed tree joint: no rows, kept for the report.
struct MergedJoint {
  std::string name;
  std::string parent, child;
};

enum class PrimitiveKind {
  Point,       // 3 rows: r_j + A_j s_j − r_i − A_i s_i = 0
  Dot1,        // 1 row:  (A_i a_i)·(A_j a_j) = 0
  Dot2,        // 1 row:  (A_i a_i)·d_ij = 0, d_ij = r_j + A_j s_j − r_i − A_i s_i
  Distance,    // 1 row:  (d_ij·d_ij − L²) / (2L) = 0
  Coordinate,  // 1 row:  q(follower) − ratio·q(leader) − offset = 0
  Driver,      // 1 row:  q(joint) − f(t) = 0 (rheonomic; f from the scene)
};

// One primitive instance. Bodies i and j are bodies[0] and bodies[1]; a Coordinate term lists
// the leader's two bodies, then the follower's. slots[k] is the position of bodies[k] among the
// sorted body columns of the term's rows (the row's sparsity pattern), or -1 for the ground.
struct ConstraintTerm {
  PrimitiveKind kind = PrimitiveKind::Point;
  int owner = 0;                    // joint index, or coupling index for Coordinate
  int row = 0;                      // first row in Φ
  std::array<int, 4> bodies{kGround, kGround, kGround, kGround};
  std::array<int, 4> slots{-1, -1, -1, -1};
  Vec3 s_i = Vec3::Zero(), s_j = Vec3::Zero();  // points, body frames
  Vec3 a_i = Vec3::Zero(), a_j = Vec3::Zero();  // vectors, body frames
  double length = 0.0;
  std::string label;                // e.g. "point", "f_p·h_s"
};

int term_rows(PrimitiveKind kind);

class Model {
 public:
  std::string name;
  std::string file;
  std::vector<Body> bodies;
  std::vector<Link> links;                  // every link of the file, in file order
  std::vector<int> tree_order;              // tree joints (indices in tree_joints) root-to-leaves
  std::vector<JointSpec> tree_joints;       // every tree joint as written (incl. fixed), for kinematics
  std::vector<Joint> joints;                // moving tree joints, then loop closures: the rows' owners
  std::vector<int> joint_of_tree_joint;     // tree joint -> index in `joints`, -1 when merged (fixed)
  std::vector<Coupling> couplings;
  std::vector<MergedJoint> merged;
  std::vector<SpringDamper> spring_dampers;
  std::vector<BumpStop> bump_stops;
  std::vector<AntiRollBar> antiroll_bars;
  std::vector<Tire> tires;
  std::vector<Driver> drivers;
  std::vector<ModelElement> elements;       // resolved by their kinds (model_element.hpp), in file order
  std::vector<ConstraintTerm> terms;
  int root_link = 0;

  // Φ_q sparsity (row-major): row r has columns of the bodies row_bodies[row_ptr[r] .. row_ptr[r+1]).
  std::vector<int> row_ptr;
  std::vector<int> row_bodies;
  std::vector<std::string> row_labels;      // "joint 'name' row 'label'"
  std::vector<int> row_owner_joint;         // joint index, or -(coupling+1)

  int nb() const { return static_cast<int>(bodies.size()); }
  int ngc() const { return 6 * nb(); }      // generalized (velocity) coordinates
  int nq() const { return 7 * nb(); }       // position coordinates (r, quaternion) per body
  int ncn() const { return row_ptr.empty() ? 0 : static_cast<int>(row_ptr.size()) - 1; }

  int find_link(const std::string& name) const;
  int find_joint(const std::string& name) const;   // in `joints`
  int find_tree_joint(const std::string& name) const;  // in `tree_joints` (fixed ones included)
  int find_body(const std::string& name) const;
  // The elements of one kind (model_element.hpp), in file order.
  std::vector<const ModelElement*> elements_of(const ModelElementKind& kind) const;
  // Builds the name indexes that make the find_* lookups O(1) (build_model calls it last; a Model
  // assembled by hand without it is searched linearly). Names are unique per kind (checked there).
  void index_names();

 private:
  std::unordered_map<std::string, int> link_index_, joint_index_, tree_joint_index_, body_index_;
};

// out = M x for the velocity coordinates (6·nb): M = diag(m_b I₃, J'_b) per body, the mass matrix
// of Eqs. 17, 21 and 23.
inline void multiply_mass(const Model& model, const VecX& x, VecX& out) {
  out.resize(x.size());
  for (int b = 0; b < model.nb(); ++b) {
    out.segment<3>(6 * b) = model.bodies[b].mass * x.segment<3>(6 * b);
    out.segment<3>(6 * b + 3) = model.bodies[b].inertia * x.segment<3>(6 * b + 3);
  }
}

}  // namespace loopsim
