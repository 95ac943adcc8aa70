#include "model/model_builder.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <set>
#include <sstream>

namespace loopsim {

MassProperties combine_mass_properties(const std::vector<MassPart>& parts) {
  MassProperties out;
  for (const auto& part : parts) {
    out.mass += part.mass;
    out.com += part.mass * part.com;
  }
  if (out.mass <= 0.0) return out;
  out.com /= out.mass;
  for (const auto& part : parts) {
    // Parallel-axis (Steiner) theorem: J_c = R J Rᵀ + m (|d|² I − d dᵀ), d = c_part − c.
    const Vec3 d = part.com - out.com;
    out.inertia += part.R_FI * part.inertia * part.R_FI.transpose() +
                   part.mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  out.inertia = 0.5 * (out.inertia + out.inertia.transpose());
  return out;
}

namespace {

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

// Checks one link's <inertial>: negative mass or a tensor that is not positive semi-definite are
// errors; a singular tensor (some principal moment zero, as planar models write it) is a warning.
// A tensor that violates the triangle inequality (J1 + J2 ≥ J3 for principal moments; published
// models do, by a few per cent) is repaired with a warning: the two smaller moments are raised by
// half the deficit each, J1' + J2' = J3 (the boundary: a flat body), about the same principal
// axes; the largest moment, which the data are surest of, is kept.
void check_inertial(LinkSpec& link, Diagnostics& diagnostics) {
  InertialSpec& in = *link.inertial;
  if (!std::isfinite(in.mass)) throw InputError(in.where, "link '" + link.name + "' has a mass that is not a finite number");
  if (in.mass < 0.0)
    throw InputError(in.where, "link '" + link.name + "' has negative mass " + fmt(in.mass) + " kg");
  if (!in.inertia.allFinite())
    throw InputError(in.where, "link '" + link.name + "' has an inertia that is not finite");
  Eigen::SelfAdjointEigenSolver<Mat3> eig(in.inertia, Eigen::EigenvaluesOnly);
  const Vec3 J = eig.eigenvalues();  // ascending
  // Relative tolerance: the eigen-solver is backward stable to ~ε·|J|; 1e-9 leaves room for
  // inertias written with 9-10 significant digits.
  const double tol = 1e-9 * std::max(J.cwiseAbs().maxCoeff(), 1e-300);
  const std::string moments = fmt(J(0)) + ", " + fmt(J(1)) + ", " + fmt(J(2)) + " kg·m²";
  if (J(0) < -tol)
    throw InputError(in.where, "link '" + link.name + "' has an inertia that is not positive definite (principal moments " + moments + ")");
  const bool singular = J(0) <= tol;
  if (J(0) + J(1) < J(2) - tol && !singular) {
    Eigen::SelfAdjointEigenSolver<Mat3> full(in.inertia);
    const double half_deficit = 0.5 * (J(2) - J(0) - J(1));
    const Vec3 repaired(J(0) + half_deficit, J(1) + half_deficit, J(2));
    in.inertia = full.eigenvectors() * repaired.asDiagonal() * full.eigenvectors().transpose();
    in.inertia = 0.5 * (in.inertia + in.inertia.transpose());
    diagnostics.warn(in.where, "link '" + link.name + "' has an inertia that violates the triangle inequality J1 + J2 >= J3 (principal moments " +
                                   moments + ", by " + fmt(100.0 * (J(2) - J(0) - J(1)) / J(2)) + " % of J3): repaired to " + fmt(repaired(0)) +
                                   ", " + fmt(repaired(1)) + ", " + fmt(repaired(2)) + " kg·m² (the two smaller moments raised by half the deficit each)");
    return;
  }
  if (singular && in.mass > 0.0)
    diagnostics.warn(in.where, "link '" + link.name + "' has a singular inertia (principal moments " + moments +
                                   "): accepted as a planar or point-mass idealization; the joints must fix the rotations it does not resist");
}

struct Frames {  // axis triad of a joint, in the joint frame: columns f, g, h (h = axis)
  Vec3 f, g, h;
};

Frames axis_frames(const Vec3& axis) {
  const Mat3 C = frame_with_z_axis(axis);
  return {C.col(0), C.col(1), C.col(2)};
}

class Builder {
 public:
  Builder(const RobotSpec& spec, Diagnostics& d) : spec_(spec), diag_(d) {}  // a copy: repairs edit it

  Model build() {
    m_.name = spec_.name;
    m_.file = spec_.file;
    index_links();
    build_tree();
    check_links();
    weld_bodies();
    add_tree_joints();
    add_loops();
    add_couplings();
    add_spring_dampers();
    add_force_elements();
    add_model_elements();
    make_terms();
    m_.index_names();
    return std::move(m_);
  }

 private:
  RobotSpec spec_;
  Diagnostics& diag_;
  Model m_;
  std::map<std::string, int> link_index_;
  std::vector<std::vector<int>> children_;  // link -> tree joints whose parent it is
  std::vector<Transform> X_TL_;             // link frame in its weld-group top link's frame
  std::vector<int> top_of_;                 // weld-group top link of each link

  int link_or_throw(const std::string& name, const SourceLocation& where, const std::string& what) {
    auto it = link_index_.find(name);
    if (it == link_index_.end())
      throw InputError(where, what + " names unknown link '" + name + "'");
    return it->second;
  }

  void index_links() {
    if (spec_.links.empty())
      throw InputError({spec_.file, 0}, "the model has no <link>");
    for (const auto& l : spec_.links) {
      if (!link_index_.emplace(l.name, static_cast<int>(m_.links.size())).second)
        throw InputError(l.where, "link '" + l.name + "' is defined twice");
      Link link;
      link.name = l.name;
      link.where = l.where;
      link.visuals = l.visuals;
      link.collisions = l.collisions;
      m_.links.push_back(std::move(link));
    }
    std::set<std::string> names;
    auto unique = [&](const std::string& n, const SourceLocation& w, const char* what) {
      if (!names.insert(n).second) throw InputError(w, std::string(what) + " '" + n + "' reuses a joint or loop name");
    };
    for (const auto& j : spec_.joints) unique(j.name, j.where, "joint");
    for (const auto& j : spec_.loops) unique(j.name, j.where, "loop");
  }

  void build_tree() {
    const int nl = static_cast<int>(m_.links.size());
    children_.assign(nl, {});
    m_.tree_joints = spec_.joints;
    for (size_t k = 0; k < spec_.joints.size(); ++k) {
      const auto& j = spec_.joints[k];
      const int p = link_or_throw(j.parent, j.where, "joint '" + j.name + "'");
      const int c = link_or_throw(j.child, j.where, "joint '" + j.name + "'");
      if (p == c) throw InputError(j.where, "joint '" + j.name + "' connects link '" + j.child + "' to itself");
      if (m_.links[c].parent_joint >= 0) {
        const auto& first = spec_.joints[m_.links[c].parent_joint];
        throw InputError(j.where, "link '" + j.child + "' has two parents: joint '" + first.name + "' (line " +
                                      std::to_string(first.where.line) + ") and joint '" + j.name +
                                      "'; a tree joint can give a link only one parent, close the loop with a <loop> element instead");
      }
      m_.links[c].parent_joint = static_cast<int>(k);
      children_[p].push_back(static_cast<int>(k));
    }
    std::vector<int> roots;
    for (int i = 0; i < nl; ++i)
      if (m_.links[i].parent_joint < 0) roots.push_back(i);
    if (roots.empty())
      throw InputError(spec_.joints.front().where, "the tree joints form a cycle and no link is the root; close kinematic loops with <loop> elements");
    if (roots.size() > 1) {
      const auto& second = m_.links[roots[1]];
      throw InputError(second.where, "link '" + second.name + "' has no parent joint, but link '" + m_.links[roots[0]].name +
                                         "' is already the root; every link but one must be the child of a joint");
    }
    m_.root_link = roots[0];
    // Breadth-first order from the root; any link not reached sits on a cycle of tree joints.
    std::vector<bool> seen(nl, false);
    std::queue<int> todo;
    todo.push(m_.root_link);
    seen[m_.root_link] = true;
    while (!todo.empty()) {
      const int l = todo.front();
      todo.pop();
      for (int k : children_[l]) {
        m_.tree_order.push_back(k);
        const int c = link_index_.at(spec_.joints[k].child);
        seen[c] = true;
        todo.push(c);
      }
    }
    for (int i = 0; i < nl; ++i)
      if (!seen[i]) {
        const auto& j = spec_.joints[m_.links[i].parent_joint];
        throw InputError(j.where, "joint '" + j.name + "' closes a cycle of tree joints; write the closing joint as a <loop> element");
      }
  }

  void check_links() {
    for (auto& l : spec_.links)
      if (l.inertial) check_inertial(l, diag_);
  }

  bool welds(int tree_joint) const { return spec_.joints[tree_joint].type == JointType::Fixed; }

  void weld_bodies() {
    const int nl = static_cast<int>(m_.links.size());
    X_TL_.assign(nl, Transform{});
    top_of_.assign(nl, -1);
    top_of_[m_.root_link] = m_.root_link;
    for (int k : m_.tree_order) {
      const auto& j = spec_.joints[k];
      const int p = link_index_.at(j.parent), c = link_index_.at(j.child);
      if (welds(k)) {
        top_of_[c] = top_of_[p];
        X_TL_[c] = X_TL_[p] * j.X_PJ;
      } else {
        top_of_[c] = c;
      }
    }
    // Bodies in tree order of their top links, so body indices follow the file's structure.
    std::map<int, int> body_of_top;
    std::vector<int> tops;
    for (int k : m_.tree_order) {
      const int c = link_index_.at(spec_.joints[k].child);
      if (!welds(k)) tops.push_back(c);
    }
    for (int t : tops) {
      body_of_top[t] = static_cast<int>(m_.bodies.size());
      Body b;
      b.name = m_.links[t].name;
      m_.bodies.push_back(b);
    }
    std::vector<std::vector<MassPart>> parts(m_.bodies.size());
    for (int l = 0; l < nl; ++l) {
      const int t = top_of_[l];
      if (t == m_.root_link) continue;  // ground
      const int b = body_of_top.at(t);
      m_.links[l].body = b;
      m_.bodies[b].links.push_back(l);
      const auto& in = spec_.links[l].inertial;
      if (in && in->mass > 0.0) {
        const Transform X_TI = X_TL_[l] * in->X_LI;
        parts[b].push_back({in->mass, X_TI.p, X_TI.R, in->inertia});
      }
    }
    // Massless moving bodies (links between the revolutes of a ball joint written as three, a
    // dummy root made floating) get a floor, as MuJoCo's boundmass/boundinertia do: 1e-3 of the
    // lightest massive body's mass, and the inertia of a uniform sphere of 1 cm radius with it.
    double lightest = 0.0;
    for (const auto& p : parts) {
      const double m = combine_mass_properties(p).mass;
      if (m > 0.0 && (lightest == 0.0 || m < lightest)) lightest = m;
    }
    const double floor_mass = 1e-3 * lightest;
    const double floor_inertia = 0.4 * floor_mass * 1e-4;
    for (size_t b = 0; b < m_.bodies.size(); ++b) {
      Body& body = m_.bodies[b];
      const int t = m_.find_link(body.name);
      MassProperties mp = combine_mass_properties(parts[b]);
      if (!(mp.mass > 0.0)) {
        const auto& j = spec_.joints[m_.links[t].parent_joint];
        const std::string what = "link '" + body.name + "' moves (joint '" + j.name + "') but has zero mass";
        if (!(floor_mass > 0.0))
          throw InputError(spec_.links[t].where, what + ", and no moving body has mass; give it an <inertial> with positive mass or weld it to a massive link with a fixed joint");
        diag_.warn(spec_.links[t].where, what + ": given " + fmt(floor_mass) + " kg and inertia " + fmt(floor_inertia) +
                                             " kg·m² about each axis (1e-3 of the lightest massive body, a 1 cm sphere)");
        mp.mass = floor_mass;
        mp.com = Vec3::Zero();
        mp.inertia = floor_inertia * Mat3::Identity();
        parts[b].clear();
      }
      // Body axes: those of the top link's inertial frame (the URDF <inertial> frame), else the
      // link frame; origin at the welded group's centre of mass.
      const auto& top_in = spec_.links[t].inertial;
      const Mat3 R_TB = (top_in && parts[b].size() == 1 && top_in->mass > 0.0) ? top_in->X_LI.R : Mat3::Identity();
      const Transform X_TB{R_TB, mp.com};
      body.mass = mp.mass;
      body.inertia = R_TB.transpose() * mp.inertia * R_TB;
      const Transform X_BT = X_TB.inverse();
      for (int l : body.links) m_.links[l].X_BL = X_BT * X_TL_[l];
    }
    for (int l = 0; l < nl; ++l)
      if (m_.links[l].body == kGround) m_.links[l].X_BL = X_TL_[l];  // root frame = world
  }

  // stableNorm: an axis like (-1e308, 0, 1e308) is a direction; its plain norm overflows to inf.
  static Vec3 unit_axis(const JointSpec& j, const Vec3& a, const char* which) {
    if (!a.allFinite() || a.stableNorm() < 1e-12)
      throw InputError(j.where, std::string(j.is_loop ? "loop '" : "joint '") + j.name + "' has a zero " + which);
    return a.stableNormalized();
  }

  Joint make_joint(const JointSpec& j, int p_link, int c_link) {
    Joint out;
    out.name = j.name;
    out.where = j.where;
    out.type = j.type;
    out.is_loop = j.is_loop;
    out.spelling = j.spelling;
    out.parent_link = p_link;
    out.child_link = c_link;
    out.body_p = m_.links[p_link].body;
    out.body_s = m_.links[c_link].body;
    out.X_PJ = m_.links[p_link].X_BL * j.X_PJ;
    out.X_SJ = m_.links[c_link].X_BL * j.X_CJ;
    const bool needs_axis = j.type != JointType::Fixed && j.type != JointType::Floating &&
                            j.type != JointType::Spherical && j.type != JointType::Distance;
    out.axis = needs_axis ? unit_axis(j, j.axis, "<axis>") : (j.axis.allFinite() && j.axis.stableNorm() > 0 ? j.axis.stableNormalized() : Vec3::UnitX());
    if (j.type == JointType::Universal) {
      if (!j.axis2)
        throw InputError(j.where, std::string(j.is_loop ? "loop '" : "joint '") + j.name + "' is universal but has no <axis2>");
      const Vec3 a2 = unit_axis(j, *j.axis2, "<axis2>");
      // The cross must be a proper one at the zero pose: the two axes are perpendicular there.
      if (std::abs(a2.dot(out.axis)) > 1e-6)
        throw InputError(j.where, "universal loop '" + j.name + "': <axis> and <axis2> must be perpendicular (their dot product is " + fmt(a2.dot(out.axis)) + ")");
      out.axis2 = a2;
    }
    if ((j.type == JointType::Distance || j.type == JointType::RevoluteSpherical) && !(j.length > 0.0 && std::isfinite(j.length)))
      throw InputError(j.where, std::string(to_string(j.type)) + " loop '" + j.name + "' needs <length value=\"...\"/> with a positive length");
    if (j.limits && j.limits->lower > j.limits->upper && j.type != JointType::Continuous)
      throw InputError(j.where, "joint '" + j.name + "' has <limit> lower > upper");
    out.limits = j.limits;
    out.damping = j.damping;
    out.friction = j.friction;
    out.length = j.length;
    out.rows = constraint_rows(j.type);
    return out;
  }

  void add_tree_joints() {
    m_.joint_of_tree_joint.assign(spec_.joints.size(), -1);
    for (int k : m_.tree_order) {
      const auto& j = spec_.joints[k];
      const int p = link_index_.at(j.parent), c = link_index_.at(j.child);
      if (welds(k)) {
        m_.merged.push_back({j.name, j.parent, j.child});
        continue;
      }
      if ((j.type == JointType::Spherical && j.spelling == "joint") || j.type == JointType::Universal ||
          j.type == JointType::Cylindrical || j.type == JointType::Distance || j.type == JointType::RevoluteSpherical)
        throw InputError(j.where, "joint '" + j.name + "' has type '" + std::string(to_string(j.type)) +
                                      "', which URDF does not have; write it as a <loop> element");
      m_.joint_of_tree_joint[k] = static_cast<int>(m_.joints.size());
      m_.joints.push_back(make_joint(j, p, c));
    }
  }

  void add_loops() {
    for (const auto& j : spec_.loops) {
      const std::string what = "loop '" + j.name + "'";
      const int p = link_or_throw(j.parent, j.where, what);
      const int c = link_or_throw(j.child, j.where, what);
      const int bp = m_.links[p].body, bs = m_.links[c].body;
      if (bp == bs)
        throw InputError(j.where, what + " connects '" + j.parent + "' and '" + j.child + "', which are " +
                                      (bp == kGround ? "both fixed to the ground" : "welded into the same body") + ": it constrains nothing");
      if (j.type == JointType::Floating)
        throw InputError(j.where, what + " is floating: a loop that constrains nothing; remove it");
      m_.joints.push_back(make_joint(j, p, c));
    }
  }

  int coordinate_joint(const std::string& name, const SourceLocation& where, const std::string& what) {
    for (size_t k = 0; k < spec_.joints.size(); ++k)
      if (spec_.joints[k].name == name) {
        const int j = m_.joint_of_tree_joint[k];
        if (j < 0 || !has_scalar_coordinate(m_.joints[j].type))
          throw InputError(where, what + " relates joint '" + name + "', which has no single coordinate (it is " +
                                      std::string(to_string(spec_.joints[k].type)) + ")");
        return j;
      }
    throw InputError(where, what + " names unknown joint '" + name + "'");
  }

  void add_couplings() {
    for (const auto& c : spec_.couplings) {
      const std::string what = c.spelling + " '" + c.name + "'";
      Coupling out;
      out.name = c.name;
      out.where = c.where;
      out.spelling = c.spelling;
      out.ratio = c.ratio;
      out.offset = c.offset;
      auto joint_of_link = [&](const std::string& link) {
        const int l = link_or_throw(link, c.where, what);
        if (m_.links[l].parent_joint < 0) throw InputError(c.where, what + " names the root link '" + link + "', which has no joint");
        return spec_.joints[m_.links[l].parent_joint].name;
      };
      const std::string leader = c.leader_joint.empty() ? joint_of_link(c.leader_link) : c.leader_joint;
      const std::string follower = c.follower_joint.empty() ? joint_of_link(c.follower_link) : c.follower_joint;
      out.leader = coordinate_joint(leader, c.where, what);
      out.follower = coordinate_joint(follower, c.where, what);
      if (out.leader == out.follower) throw InputError(c.where, what + " relates joint '" + leader + "' to itself");
      if (!std::isfinite(out.ratio) || !std::isfinite(out.offset))
        throw InputError(c.where, what + " has a ratio or offset that is not a finite number");
      m_.couplings.push_back(out);
    }
  }

  // A force element's two link points as body points (name, location, bodies, points in the body
  // frames); the two must be on different bodies.
  template <class Spec, class Element>
  void resolve_point_pair(const Spec& spec, const std::string& what, Element& out) {
    const int p = link_or_throw(spec.predecessor, spec.where, what);
    const int c = link_or_throw(spec.successor, spec.where, what);
    out.name = spec.name;
    out.where = spec.where;
    out.body_i = m_.links[p].body;
    out.body_j = m_.links[c].body;
    if (out.body_i == out.body_j) throw InputError(spec.where, what + " connects two points of one rigid body");
    out.s_i = m_.links[p].X_BL * spec.p_P;
    out.s_j = m_.links[c].X_BL * spec.p_S;
  }

  void add_spring_dampers() {
    for (const auto& sd : spec_.spring_dampers) {
      const std::string what = "spring_damper '" + sd.name + "'";
      SpringDamper out;
      resolve_point_pair(sd, what, out);
      if (!(sd.stiffness >= 0.0) || !(sd.damping >= 0.0) || !(sd.free_length >= 0.0))
        throw InputError(sd.where, what + " needs non-negative stiffness, damping and free_length");
      out.stiffness = sd.stiffness;
      out.damping = sd.damping;
      out.free_length = sd.free_length;
      if (!(sd.degressivity >= 0.0)) throw InputError(sd.where, what + " needs a non-negative damping_degressivity");
      out.degressivity = sd.degressivity;
      // Both set only through model_overrides (the reader refuses both in a file): say so rather
      // than ignore the override.
      if (!sd.spring_law.empty() && sd.stiffness != 0.0)
        throw InputError(sd.where, what + " has a <force_deflection> law and a stiffness (set by an override?); give one");
      if (!sd.damper_law.empty() && (sd.damping != 0.0 || sd.degressivity != 0.0))
        throw InputError(sd.where, what + " has a <force_velocity> law and a damping (set by an override?); give one");
      out.spring_law = sd.spring_law;
      out.damper_law = sd.damper_law;
      m_.spring_dampers.push_back(out);
    }
  }

  void add_force_elements() {
    for (const auto& bs : spec_.bump_stops) {
      const std::string what = "bump_stop '" + bs.name + "'";
      BumpStop out;
      resolve_point_pair(bs, what, out);
      if (!(bs.stiffness >= 0.0) || !(bs.min_length >= 0.0) || !(bs.max_length >= bs.min_length))
        throw InputError(bs.where, what + " needs stiffness >= 0 and 0 <= min_length <= max_length");
      if (bs.stiffness != 0.0 && !bs.compression_law.empty() && !bs.extension_law.empty())
        throw InputError(bs.where, what + " has <force_deflection> laws at both ends and a stiffness (set by an override?); give one");
      out.stiffness = bs.stiffness;
      out.min_length = bs.min_length;
      out.max_length = bs.max_length;
      out.compression_law = bs.compression_law;
      out.extension_law = bs.extension_law;
      m_.bump_stops.push_back(out);
    }
    for (const auto& a : spec_.antiroll_bars) {
      const std::string what = "antiroll_bar '" + a.name + "'";
      const int f = link_or_throw(a.frame, a.where, what);
      const int l = link_or_throw(a.left, a.where, what);
      const int r = link_or_throw(a.right, a.where, what);
      if (!(a.stiffness >= 0.0)) throw InputError(a.where, what + " needs a non-negative stiffness");
      AntiRollBar out;
      out.name = a.name;
      out.where = a.where;
      out.frame = m_.links[f].body;
      out.left = m_.links[l].body;
      out.right = m_.links[r].body;
      if (out.left == out.right || out.left == out.frame || out.right == out.frame)
        throw InputError(a.where, what + " needs its frame, left and right links on three different bodies");
      out.up = m_.links[f].X_BL.R.col(2);
      out.o = m_.links[f].X_BL.p;
      out.s_L = m_.links[l].X_BL * a.p_L;
      out.s_R = m_.links[r].X_BL * a.p_R;
      out.stiffness = a.stiffness;
      m_.antiroll_bars.push_back(out);
    }
    for (const auto& t : spec_.tires) {
      const std::string what = "tire '" + t.name + "'";
      const int l = link_or_throw(t.link, t.where, what);
      Tire out;
      out.name = t.name;
      out.where = t.where;
      out.link = t.link;
      out.body = m_.links[l].body;
      if (out.body == kGround) throw InputError(t.where, what + " is on link '" + t.link + "', which is welded to the ground");
      if (!(t.radius > 0.0) || !(t.width >= 0.0)) throw InputError(t.where, what + " needs radius > 0 and width >= 0");
      if (!t.axis.allFinite() || !(t.axis.stableNorm() > 1e-12)) throw InputError(t.where, what + " has a zero <axis>");
      out.center = m_.links[l].X_BL * t.center;
      out.axis = (m_.links[l].X_BL.R * t.axis.stableNormalized()).normalized();
      out.radius = t.radius;
      out.width = t.width;
      out.groups = t.groups;
      out.group_where = t.group_where;
      for (const auto& other : m_.tires)
        if (other.name == t.name) throw InputError(t.where, what + " is declared twice");
      m_.tires.push_back(out);
    }
    for (const auto& d : spec_.drivers) {
      const std::string what = "driver '" + d.name + "'";
      Driver out;
      out.name = d.name;
      out.where = d.where;
      // Any moving joint or loop with one coordinate can be driven (a rack on a tree joint, a
      // crank on a loop alike).
      const auto it = std::find_if(m_.joints.begin(), m_.joints.end(), [&](const Joint& j) { return j.name == d.joint; });
      if (it == m_.joints.end()) {
        const bool fixed = std::any_of(spec_.joints.begin(), spec_.joints.end(), [&](const JointSpec& j) { return j.name == d.joint; });
        throw InputError(d.where, what + (fixed ? " relates joint '" + d.joint + "', which is fixed" : " names unknown joint '" + d.joint + "'"));
      }
      if (!has_scalar_coordinate(it->type))
        throw InputError(d.where, what + " relates joint '" + d.joint + "', which has no single coordinate (it is " +
                                      std::string(to_string(it->type)) + ")");
      out.joint = static_cast<int>(it - m_.joints.begin());
      m_.drivers.push_back(out);
    }
  }

  // Elements read by their kinds (model_element.hpp): each kind resolves its own, against the
  // bodies, links and joints built so far. A name is unique within its kind.
  void add_model_elements() {
    for (const ModelElementSpec& e : spec_.elements) {
      for (const ModelElement& other : m_.elements)
        if (other.kind == e.kind && other.name == e.name)
          throw InputError(e.where, std::string(e.kind->tag()) + " '" + e.name + "' is declared twice (first at line " +
                                        std::to_string(other.where.line) + ")");
      m_.elements.push_back({e.kind, e.name, e.where, e.kind->resolve(m_, e)});
    }
  }

  void push(ConstraintTerm t, const std::string& owner_label, int owner_joint) {
    t.row = m_.ncn();
    if (m_.row_ptr.empty()) m_.row_ptr.push_back(0);
    // The row's columns: the distinct moving bodies the term touches, ascending.
    std::vector<int> cols;
    for (int b : t.bodies)
      if (b != kGround) cols.push_back(b);
    std::sort(cols.begin(), cols.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    for (int k = 0; k < 4; ++k)
      t.slots[k] = t.bodies[k] == kGround ? -1
                                          : static_cast<int>(std::find(cols.begin(), cols.end(), t.bodies[k]) - cols.begin());
    const int n = term_rows(t.kind);
    static const char* xyz[3] = {".x", ".y", ".z"};
    for (int r = 0; r < n; ++r) {
      m_.row_bodies.insert(m_.row_bodies.end(), cols.begin(), cols.end());
      m_.row_ptr.push_back(static_cast<int>(m_.row_bodies.size()));
      m_.row_labels.push_back(owner_label + " row '" + t.label + (n == 3 ? xyz[r] : "") + "'");
      m_.row_owner_joint.push_back(owner_joint);
    }
    m_.terms.push_back(std::move(t));
  }

  void make_terms() {
    for (size_t ji = 0; ji < m_.joints.size(); ++ji) {
      Joint& j = m_.joints[ji];
      j.first_row = m_.ncn();
      const Frames F = axis_frames(j.axis);
      const Mat3& Rp = j.X_PJ.R;
      const Mat3& Rs = j.X_SJ.R;
      const std::string owner = std::string(j.is_loop ? "loop '" : "joint '") + j.name + "'";
      auto base = [&](PrimitiveKind k, std::string label) {
        ConstraintTerm t;
        t.kind = k;
        t.owner = static_cast<int>(ji);
        t.bodies = {j.body_p, j.body_s, kGround, kGround};
        t.s_i = j.X_PJ.p;
        t.s_j = j.X_SJ.p;
        t.label = std::move(label);
        return t;
      };
      auto point = [&] { push(base(PrimitiveKind::Point, "point"), owner, static_cast<int>(ji)); };
      auto dot1 = [&](const Vec3& ap, const char* np, const Vec3& as, const char* ns) {
        ConstraintTerm t = base(PrimitiveKind::Dot1, std::string(np) + "_p·" + ns + "_s");
        t.a_i = Rp * ap;
        t.a_j = Rs * as;
        push(t, owner, static_cast<int>(ji));
      };
      auto dot2 = [&](const Vec3& ap, const char* np) {
        ConstraintTerm t = base(PrimitiveKind::Dot2, std::string(np) + "_p·d");
        t.a_i = Rp * ap;
        push(t, owner, static_cast<int>(ji));
      };
      switch (j.type) {
        case JointType::Revolute:
        case JointType::Continuous:
          point();
          dot1(F.f, "f", F.h, "h");
          dot1(F.g, "g", F.h, "h");
          break;
        case JointType::Fixed:
          point();
          dot1(F.h, "h", F.f, "f");
          dot1(F.h, "h", F.g, "g");
          dot1(F.f, "f", F.g, "g");
          break;
        case JointType::Prismatic:
        case JointType::Cylindrical:
          dot1(F.f, "f", F.h, "h");
          dot1(F.g, "g", F.h, "h");
          dot2(F.f, "f");
          dot2(F.g, "g");
          if (j.type == JointType::Prismatic) dot1(F.f, "f", F.g, "g");
          break;
        case JointType::Planar:
          dot1(F.f, "f", F.h, "h");
          dot1(F.g, "g", F.h, "h");
          dot2(F.h, "h");
          break;
        case JointType::Spherical:
          point();
          break;
        case JointType::Universal: {
          ConstraintTerm t = base(PrimitiveKind::Dot1, "axis_p·axis2_s");
          point();
          t.a_i = Rp * j.axis;
          t.a_j = Rs * j.axis2;
          push(t, owner, static_cast<int>(ji));
          break;
        }
        case JointType::Distance: {
          ConstraintTerm t = base(PrimitiveKind::Distance, "distance");
          t.length = j.length;
          push(t, owner, static_cast<int>(ji));
          break;
        }
        case JointType::RevoluteSpherical: {
          // The rod from the revolute's point (predecessor) to the sphere's centre (successor):
          // its length, and square to the revolute's axis.
          ConstraintTerm d = base(PrimitiveKind::Distance, "distance");
          d.length = j.length;
          push(d, owner, static_cast<int>(ji));
          ConstraintTerm t = base(PrimitiveKind::Dot2, "axis_p·d");
          t.a_i = Rp * j.axis;
          push(t, owner, static_cast<int>(ji));
          break;
        }
        case JointType::Floating:
          break;
      }
    }
    for (size_t ci = 0; ci < m_.couplings.size(); ++ci) {
      Coupling& c = m_.couplings[ci];
      c.row = m_.ncn();
      ConstraintTerm t;
      t.kind = PrimitiveKind::Coordinate;
      t.owner = static_cast<int>(ci);
      const Joint& a = m_.joints[c.leader];
      const Joint& b = m_.joints[c.follower];
      t.bodies = {a.body_p, a.body_s, b.body_p, b.body_s};
      t.label = "q(" + b.name + ") = " + fmt(c.ratio) + "·q(" + a.name + ")" + (c.offset != 0 ? " + " + fmt(c.offset) : "");
      push(t, c.spelling + " '" + c.name + "'", -static_cast<int>(ci) - 1);
    }
    for (size_t di = 0; di < m_.drivers.size(); ++di) {
      Driver& d = m_.drivers[di];
      d.row = m_.ncn();
      ConstraintTerm t;
      t.kind = PrimitiveKind::Driver;
      t.owner = static_cast<int>(di);
      const Joint& j = m_.joints[d.joint];
      t.bodies = {j.body_p, j.body_s, kGround, kGround};
      t.label = "q(" + j.name + ") = f(t)";
      push(t, "driver '" + d.name + "'", d.joint);
    }
    if (m_.row_ptr.empty()) m_.row_ptr.push_back(0);
  }
};

}  // namespace

Model build_model(const RobotSpec& spec, Diagnostics& diagnostics) { return Builder(spec, diagnostics).build(); }

}  // namespace loopsim
