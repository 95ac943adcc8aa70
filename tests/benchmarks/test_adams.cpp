// Single joints against ADAMS (Project Chrono's data/testing/joints, in ../shared/adams-joints):
// each translation in models/benchmarks/adams/ is run in-process, its outputs converted to the
// quantities and frames of ADAMS's requests, and compared with ADAMS's files and with an
// independent solution of the same mechanism in its one generalized coordinate (RK4, h = 1e-4 s).
// Tolerances: models/benchmarks/adams/README.md. Also the joint reactions (src/sim/reactions.hpp)
// against statics, a dynamic closed form and the Newton–Euler balance of every body.
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "dynamics/constraints.hpp"
#include "dynamics/force_elements.hpp"
#include "io/csv_outputs.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/reactions.hpp"
#include "sim/simulation.hpp"
#include "test_util.hpp"

namespace loopsim {
namespace {

namespace fs = std::filesystem;
using Vec4 = Eigen::Vector4d;

constexpr double kG = 9.80665;  // ACCGRAV KGRAV of every .adm

// ---------------------------------------------------------------------------------------------
// One output row in the quantities and frames of the ADAMS requests (README.md, "Frames").

struct Sample {
  double t = 0.0;
  Vec3 pos = Vec3::Zero(), vel = Vec3::Zero(), acc = Vec3::Zero();  // CM marker in the world
  Vec4 quat = Vec4(1, 0, 0, 0);                                       // CM marker: (e0, e1, e2, e3)
  Vec3 avel = Vec3::Zero(), aacc = Vec3::Zero();                      // world
  Vec3 rforce = Vec3::Zero(), rtorque = Vec3::Zero();                 // on the ground part, at the I marker, world
};

enum Quantity { kPos, kVel, kAcc, kQuat, kAvel, kAacc, kRforce, kRtorque, kQuantities };
const char* const kQuantityNames[kQuantities] = {"Pos", "Vel", "Acc", "Quat", "Avel", "Aacc", "Rforce", "Rtorque"};

Eigen::VectorXd value(const Sample& s, int q) {
  switch (q) {
    case kPos: return s.pos;
    case kVel: return s.vel;
    case kAcc: return s.acc;
    case kQuat: return s.quat;
    case kAvel: return s.avel;
    case kAacc: return s.aacc;
    case kRforce: return s.rforce;
    default: return s.rtorque;
  }
}

// RMS over the rows of the Euclidean norm of the difference; quaternions are compared with the
// sign that makes each of them closest to the reference's (p and −p are one rotation).
double rms(const std::vector<Sample>& a, const std::vector<Sample>& b, const std::vector<Sample>& ref, int q) {
  double sum = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    Eigen::VectorXd x = value(a[k], q), y = value(b[k], q);
    if (q == kQuat) {
      const Eigen::VectorXd r = value(ref[k], q);
      if (x.dot(r) < 0) x = -x;
      if (y.dot(r) < 0) y = -y;
    }
    sum += (x - y).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(a.size()));
}

// ---------------------------------------------------------------------------------------------
// ADAMS's request files: "# name", "#", a header row, then rows "t v1 v2 v3 [v4]".

std::vector<std::vector<double>> read_adams_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::vector<double> row;
    std::string tok;
    bool numeric = true;
    while (s >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (*end != '\0') {
        numeric = false;
        break;
      }
      row.push_back(x);
    }
    if (numeric && !row.empty()) rows.push_back(row);
  }
  return rows;
}

std::vector<Sample> read_adams(const std::string& stem) {
  const std::string base = test::shared_dir() + "/adams-joints/" + stem + "_ADAMS_";
  std::vector<Sample> out;
  for (int q = 0; q < kQuantities; ++q) {
    const auto rows = read_adams_file(base + kQuantityNames[q] + ".txt");
    if (out.empty()) out.resize(rows.size());
    if (rows.size() != out.size()) throw std::runtime_error(stem + ": " + kQuantityNames[q] + " has a different number of rows");
    for (size_t k = 0; k < rows.size(); ++k) {
      const auto& r = rows[k];
      Sample& s = out[k];
      s.t = r[0];
      const Vec3 v3 = r.size() >= 4 ? Vec3(r[1], r[2], r[3]) : Vec3::Zero();
      switch (q) {
        case kPos: s.pos = v3; break;
        case kVel: s.vel = v3; break;
        case kAcc: s.acc = v3; break;
        case kQuat: s.quat = Vec4(r[1], r[2], r[3], r[4]); break;
        case kAvel: s.avel = v3; break;
        case kAacc: s.aacc = v3; break;
        case kRforce: s.rforce = v3; break;
        default: s.rtorque = v3; break;
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The independent solution: one generalized coordinate x with ẍ = f(x, ẋ), RK4 with h = 1e-4 s
// (global error ~h⁴: below 1e-12 here), sampled every `every` seconds.

struct Coordinate {
  double x = 0.0, xd = 0.0, xdd = 0.0;
};

std::vector<Coordinate> integrate(const std::function<double(double, double)>& f, double x0, int rows, double every) {
  const int sub = 100;
  const double h = every / sub;
  std::vector<Coordinate> out;
  double x = x0, xd = 0.0;
  for (int k = 0; k < rows; ++k) {
    out.push_back({x, xd, f(x, xd)});
    for (int i = 0; i < sub; ++i) {
      const double k1x = xd, k1v = f(x, xd);
      const double k2x = xd + 0.5 * h * k1v, k2v = f(x + 0.5 * h * k1x, xd + 0.5 * h * k1v);
      const double k3x = xd + 0.5 * h * k2v, k3v = f(x + 0.5 * h * k2x, xd + 0.5 * h * k2v);
      const double k4x = xd + h * k3v, k4v = f(x + h * k3x, xd + h * k3v);
      x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      xd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  return out;
}

Vec4 wxyz(const Quat& p) { return Vec4(p.w(), p.x(), p.y(), p.z()); }

// A pendulum whose CM is L from the pivot at the origin, released horizontal along e0 and turned
// down by θ about `axis` (gravity −z: θ̈ (J + m L²) = m g L cos θ − k θ − c θ̇, see
// pendulum_reference):
//   axis +y, e0 = +x (Revolute, Spherical, RotSpring): CM = L (cos θ, 0, −sin θ);
//   axis −x, e0 = +y (Universal, Distance):            CM = L (0, cos θ, −sin θ).
struct PendulumGeometry {
  Vec3 e0, axis;        // ω = θ̇ axis
  Quat R0;              // the CM marker at θ = 0
  bool rotates = true;  // false: a body on a distance constraint keeps its orientation
};

Sample pendulum_sample(const PendulumGeometry& g, double t, const Coordinate& c, double L, double m) {
  const Vec3 u = std::cos(c.x) * g.e0 - std::sin(c.x) * Vec3::UnitZ();   // unit, pivot → CM
  const Vec3 du = -std::sin(c.x) * g.e0 - std::cos(c.x) * Vec3::UnitZ(); // du/dθ
  Sample s;
  s.t = t;
  s.pos = L * u;
  s.vel = L * c.xd * du;
  s.acc = L * (c.xdd * du - c.xd * c.xd * u);
  const Quat turn(Eigen::AngleAxisd(c.x, g.axis));
  s.quat = wxyz(g.rotates ? turn * g.R0 : g.R0);
  if (g.rotates) {
    s.avel = c.xd * g.axis;
    s.aacc = c.xdd * g.axis;
  }
  // The joint holds the pendulum: on the pendulum m a − m g, on the ground its opposite.
  s.rforce = -(m * s.acc - m * Vec3(0, 0, -kG));
  return s;
}

// ---------------------------------------------------------------------------------------------
// A loopsim run, in the ADAMS quantities, plus what its CSV sinks wrote.

struct CaseSetup {
  std::string name;        // models/benchmarks/adams/<name>.yaml
  std::string joint;       // the ADAMS JOINT/GCON as a loopsim joint ("" for none)
  double torsion_k = 0.0;  // RotSpring: the SFORCE's torque on the ground, (k θ + c θ̇) about the axis
  double torsion_c = 0.0;
  bool spring_force = false;  // TransSpring: Rforce is the spring's force on the ground
};

struct Run {
  std::vector<Sample> samples;
  std::map<std::string, std::vector<std::vector<double>>> csv;        // file stem → rows
  std::map<std::string, std::map<std::string, int>> csv_columns;      // file stem → column index
  std::vector<std::vector<double>> expected_reaction_rows;             // the pure function at the samples
};

std::vector<std::vector<double>> read_csv(const std::string& path, std::map<std::string, int>& columns) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(f, line);
  std::istringstream h(line);
  std::string name;
  for (int c = 0; std::getline(h, name, ','); ++c) columns[name] = c;
  std::vector<std::vector<double>> rows;
  while (std::getline(f, line)) {
    std::vector<double> r;
    std::istringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) r.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(r);
  }
  return rows;
}

// Evaluates the ADAMS quantities at every output time of the run.
class AdamsRecorder : public OutputSink {
 public:
  AdamsRecorder(Simulation& sim, const CaseSetup& c)
      : model_(sim.model()), setup_(c), dynamics_(sim.model(), sim.effects(), LinearSolverKind::Augmented) {
    const Scene& scene = sim.scene();
    link_ = model_.find_link("pendulum");
    body_ = model_.links[link_].body;
    for (const auto& p : scene.outputs.points)
      if (p.name == "cm") s_cm_ = model_.links[link_].X_BL * p.xyz;  // as PointsCsv: in the body frame
    joint_ = c.joint.empty() ? -1 : model_.find_joint(c.joint);
    std::vector<char> active(model_.ncn(), 1);
    for (int r : sim.redundant_rows()) active[r] = 0;
    dynamics_.kkt().set_active_rows(active);
  }

  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override {
    dynamics_.accelerations(t, q, v, z, vdot_, lambda_);
    const Transform X = body_pose(q, body_);
    const Vec3 w_body = v.segment<3>(6 * body_ + 3), wd_body = vdot_.segment<3>(6 * body_ + 3);
    Sample s;
    s.t = t;
    // Pose of the link frame (as BodiesCsv writes it): the CM marker's axes by construction.
    Quat p(X.R * model_.links[link_].X_BL.R);
    s.quat = wxyz(p);
    // The CM marker point (as PointsCsv writes it), and its acceleration from Eq. 23:
    // a_P = r̈ + α × (A s) + ω × (ω × A s), ω = A ω', α = A ω̇' (d/dt(A ω') = A ω̇').
    const Vec3 As = X.R * s_cm_;
    s.avel = X.R * w_body;
    s.aacc = X.R * wd_body;
    s.pos = X.p + As;
    s.vel = v.segment<3>(6 * body_) + X.R * w_body.cross(s_cm_);
    s.acc = vdot_.segment<3>(6 * body_) + s.aacc.cross(As) + s.avel.cross(s.avel.cross(As));
    if (joint_ >= 0) {
      const JointReaction r = joint_reactions(model_, {joint_}, q, lambda_).front();
      reaction_rows.push_back({t, r.force.x(), r.force.y(), r.force.z(), r.torque.x(), r.torque.y(), r.torque.z()});
      // ADAMS: the force on the I marker's part (the ground, our predecessor) about the I marker.
      const Joint& j = model_.joints[joint_];
      const Vec3 p_I = j.X_PJ.p;  // the predecessor is the ground: X_PJ is in the world
      s.rforce = -r.force;
      s.rtorque = -(r.torque + (r.point - p_I).cross(r.force));
      if (setup_.torsion_k != 0.0 || setup_.torsion_c != 0.0) {
        // The rotational SFORCE's torque on the ground: +(k θ + c θ̇) about the joint axis.
        const CoordinateRates c = joint_coordinate_rates(model_, joint_, q, v, std::numeric_limits<double>::quiet_NaN());
        s.rtorque += (setup_.torsion_k * c.value + setup_.torsion_c * c.rate) * (j.X_PJ.R * j.axis);
      }
    }
    if (setup_.spring_force) {
      VecX Q = VecX::Zero(model_.ngc());
      add_spring_damper_forces(model_, true, true, q, v, Q);
      const Vec3 F = Q.segment<3>(6 * body_), T_com = X.R * Q.segment<3>(6 * body_ + 3);
      s.rforce = -F;                                        // on the ground
      s.rtorque = -(T_com - (Vec3::Zero() - X.p).cross(F));  // about the ground marker (origin)
    }
    samples.push_back(s);
  }

  std::vector<Sample> samples;
  std::vector<std::vector<double>> reaction_rows;

 private:
  const Model& model_;
  CaseSetup setup_;
  Dynamics dynamics_;
  int link_ = -1, body_ = -1, joint_ = -1;
  Vec3 s_cm_ = Vec3::Zero();
  VecX vdot_, lambda_;
};

Run run_case(const CaseSetup& c) {
  const Scene scene = parse_scene_file(test::models("benchmarks/adams/" + c.name + ".yaml"));
  Diagnostics d;
  const Model model = load_model(scene.model, {}, d);
  EXPECT_TRUE(d.warnings.empty()) << c.name << ": " << (d.warnings.empty() ? "" : d.warnings.front().str());
  Simulation sim(model, scene);
  State st = sim.initial_state();
  const fs::path dir = fs::temp_directory_path() / ("loopsim_adams_" + std::to_string(::getpid()) + "_" + c.name);
  fs::create_directories(dir);
  BodiesCsv bodies(model, scene.outputs, (dir / "bodies.csv").string());
  PointsCsv points(model, scene.outputs, (dir / "points.csv").string());
  std::unique_ptr<ReactionsCsv> reactions;
  if (scene.outputs.all_reactions || !scene.outputs.reactions.empty())
    reactions = std::make_unique<ReactionsCsv>(sim, (dir / "reactions.csv").string());
  AdamsRecorder rec(sim, c);
  std::vector<OutputSink*> sinks{&bodies, &points, &rec};
  if (reactions) sinks.push_back(reactions.get());
  const RunResult result = sim.run(st, sinks);
  EXPECT_TRUE(result.ok) << c.name << ": " << result.failure;
  Run out;
  out.samples = rec.samples;
  out.expected_reaction_rows = rec.reaction_rows;
  for (const char* f : {"bodies", "points", "reactions"}) {
    const fs::path path = dir / (std::string(f) + ".csv");
    if (fs::exists(path)) out.csv[f] = read_csv(path.string(), out.csv_columns[f]);
  }
  fs::remove_all(dir);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The error budgets (README.md, "Tolerances"). For quantity q:
//   adams[q]   bounds RMS(ADAMS − reference): ADAMS's own error, measured (integration error of
//              its solver and the 6–7 significant digits of its files), rounded up;
//   loopsim[q] bounds RMS(loopsim − reference): loopsim's own error at the scene's tolerance;
// and RMS(loopsim − ADAMS) ≤ adams[q] + loopsim[q] (the triangle inequality of the RMS norm).

using Budget = std::array<double, kQuantities>;

struct Expectation {
  Budget adams{}, loopsim{};
};

void compare(const std::string& name, const std::vector<Sample>& loopsim, const std::vector<Sample>& adams,
             const std::vector<Sample>& ref, const Expectation& e) {
  ASSERT_EQ(loopsim.size(), adams.size()) << name;
  ASSERT_EQ(ref.size(), adams.size()) << name;
  for (size_t k = 0; k < adams.size(); ++k) {
    ASSERT_NEAR(loopsim[k].t, adams[k].t, 1e-9) << name << " row " << k;
    ASSERT_NEAR(ref[k].t, adams[k].t, 1e-9) << name << " row " << k;
  }
  std::printf("  %-12s %-8s %12s %12s %12s %12s\n", name.c_str(), "quantity", "loopsim-ADAMS", "tolerance", "ADAMS-ref", "loopsim-ref");
  for (int q = 0; q < kQuantities; ++q) {
    const double la = rms(loopsim, adams, ref, q), ar = rms(adams, ref, ref, q), lr = rms(loopsim, ref, ref, q);
    const double tol = e.adams[q] + e.loopsim[q];
    std::printf("  %-12s %-8s %12.3e %12.3e %12.3e %12.3e\n", name.c_str(), kQuantityNames[q], la, tol, ar, lr);
    EXPECT_LE(ar, e.adams[q]) << name << " " << kQuantityNames[q] << ": ADAMS against the independent solution";
    EXPECT_LE(lr, e.loopsim[q]) << name << " " << kQuantityNames[q] << ": loopsim against the independent solution";
    EXPECT_LE(la, tol) << name << " " << kQuantityNames[q] << ": loopsim against ADAMS";
  }
}

// The CSV files the sinks wrote hold what the recorder computed (bodies.csv: the link pose whose
// quaternion is Quat; points.csv: Pos and Vel; reactions.csv: the pure function joint_reactions).
void check_csv(const std::string& name, const Run& r) {
  const auto& b = r.csv.at("bodies");
  const auto& bc = r.csv_columns.at("bodies");
  const auto& p = r.csv.at("points");
  const auto& pc = r.csv_columns.at("points");
  ASSERT_EQ(b.size(), r.samples.size()) << name;
  ASSERT_EQ(p.size(), r.samples.size()) << name;
  double worst = 0.0;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    const Sample& s = r.samples[k];
    Vec4 q(b[k][bc.at("pendulum.qw")], b[k][bc.at("pendulum.qx")], b[k][bc.at("pendulum.qy")], b[k][bc.at("pendulum.qz")]);
    if (q.dot(s.quat) < 0) q = -q;
    worst = std::max(worst, (q - s.quat).norm());
    worst = std::max(worst, (Vec3(p[k][pc.at("cm.x")], p[k][pc.at("cm.y")], p[k][pc.at("cm.z")]) - s.pos).norm());
    worst = std::max(worst, (Vec3(p[k][pc.at("cm.vx")], p[k][pc.at("cm.vy")], p[k][pc.at("cm.vz")]) - s.vel).norm());
  }
  EXPECT_LT(worst, 1e-12) << name << ": bodies.csv / points.csv against the recorded state";
  if (r.expected_reaction_rows.empty()) return;
  ASSERT_TRUE(r.csv.count("reactions")) << name;
  const auto& rr = r.csv.at("reactions");
  ASSERT_EQ(rr.size(), r.expected_reaction_rows.size()) << name;
  double worst_r = 0.0;
  for (size_t k = 0; k < rr.size(); ++k)
    for (size_t c = 0; c < rr[k].size(); ++c) worst_r = std::max(worst_r, std::abs(rr[k][c] - r.expected_reaction_rows[k][c]));
  EXPECT_LT(worst_r, 1e-10) << name << ": reactions.csv against joint_reactions()";
}

// The cases: the independent solution of each, in its one coordinate.
constexpr double kL = 2.0, kM = 1.0, kJ = 0.1;  // pivot to CM, mass, inertia about the rotation axis
constexpr int kRows = 501;                       // 0 … 5 s every 0.01 s
constexpr double kEvery = 0.01;

std::vector<Sample> pendulum_reference(const PendulumGeometry& g, double J, double k, double c) {
  const auto f = [&](double th, double thd) { return (kM * kG * kL * std::cos(th) - k * th - c * thd) / (J + kM * kL * kL); };
  const auto coords = integrate(f, 0.0, kRows, kEvery);
  std::vector<Sample> out;
  for (int i = 0; i < kRows; ++i) {
    Sample s = pendulum_sample(g, i * kEvery, coords[i], kL, kM);
    s.rtorque = (k * coords[i].x + c * coords[i].xd) * g.axis;  // the torsional spring's torque on the ground
    out.push_back(s);
  }
  return out;
}

const Quat kRx_m90(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()));  // REULER 180D,90D,180D
const Quat kRx_p90(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));   // REULER 0,90D,0

const PendulumGeometry kAboutY{Vec3::UnitX(), Vec3::UnitY(), Quat::Identity(), true};

// Free fall of the CM marker from r0 (Prismatic, Cylindrical: the joint carries no load).
std::vector<Sample> free_fall_reference(const Vec3& r0) {
  std::vector<Sample> out;
  for (int i = 0; i < kRows; ++i) {
    const double t = i * kEvery;
    Sample s;
    s.t = t;
    s.pos = r0 + Vec3(0, 0, -0.5 * kG * t * t);
    s.vel = Vec3(0, 0, -kG * t);
    s.acc = Vec3(0, 0, -kG);
    out.push_back(s);
  }
  return out;
}

void run_and_compare(const CaseSetup& c, const std::string& adams_stem, const std::vector<Sample>& ref, const Expectation& e) {
  const std::vector<Sample> adams = read_adams(adams_stem);
  const Run r = run_case(c);
  check_csv(c.name, r);
  compare(c.name, r.samples, adams, ref, e);
}

// loopsim's own budget, every case: 1e-7 of each quantity's scale in these cases (2 m, the
// largest pendulum speed 6.2 m/s, 30 m/s², 1, 3.1 rad/s, 4.8 rad/s², 30 N, 20 N·m). At the
// scenes' dopri5 tolerance 1e-10 the error of the output samples is that of the Hermite
// interpolation between steps (it scales as tolerance^(4/5)), measured ≤ 4e-8 of the scale.
constexpr Budget kScale = {2.0, 6.2, 30.0, 1.0, 3.1, 4.8, 30.0, 20.0};
constexpr Budget kLoopsim = {1e-7 * kScale[0], 1e-7 * kScale[1], 1e-7 * kScale[2], 1e-7 * kScale[3],
                             1e-7 * kScale[4], 1e-7 * kScale[5], 1e-7 * kScale[6], 1e-7 * kScale[7]};

TEST(Adams, Revolute) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  PendulumGeometry g = kAboutY;
  g.R0 = kRx_m90;
  Expectation e;
  e.adams = {3.3e-6, 3.5e-6, 1.6e-4, 5.2e-7, 2.6e-6, 2.1e-4, 1.7e-4, 1e-14};
  e.loopsim = kLoopsim;
  run_and_compare({"Revolute", "revolute"}, "Revolute_Case01", pendulum_reference(g, kJ, 0, 0), e);
}

TEST(Adams, Spherical) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  Expectation e;
  e.adams = {4.0e-4, 1.3e-3, 5.3e-3, 1.0e-4, 4.3e-4, 7.4e-4, 5.3e-3, 1e-14};
  e.loopsim = kLoopsim;
  run_and_compare({"Spherical", "spherical"}, "Spherical_Case01", pendulum_reference(kAboutY, kJ, 0, 0), e);
}

TEST(Adams, Universal) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  const PendulumGeometry g{Vec3::UnitY(), -Vec3::UnitX(), kRx_p90, true};
  Expectation e;
  e.adams = {4.0e-4, 1.3e-3, 5.3e-3, 1.0e-4, 4.3e-4, 7.4e-4, 5.3e-3, 1e-14};
  e.loopsim = kLoopsim;
  run_and_compare({"Universal", "hooke"}, "Universal_Case01", pendulum_reference(g, kJ, 0, 0), e);
}

TEST(Adams, Distance) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  // A point on a 2 m rod: the body does not turn (no torque about its CM), so J plays no part.
  const PendulumGeometry g{Vec3::UnitY(), -Vec3::UnitX(), Quat::Identity(), false};
  Expectation e;
  e.adams = {3.3e-7, 3.5e-7, 2.7e-4, 1e-14, 1e-14, 1e-14, 2.7e-4, 1e-14};
  e.loopsim = kLoopsim;
  run_and_compare({"Distance", "distance"}, "Distance_Case01", pendulum_reference(g, 0.0, 0, 0), e);
}

TEST(Adams, RotSpring) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  PendulumGeometry g = kAboutY;
  g.R0 = kRx_m90;
  Expectation e;
  e.adams = {6.8e-7, 4.3e-6, 2.5e-4, 1.6e-7, 2.2e-6, 1.7e-4, 2.5e-4, 6.5e-5};
  e.loopsim = kLoopsim;
  CaseSetup c{"RotSpring", "revolute", 200.0, 10.0};
  run_and_compare(c, "RotSpring_Case01", pendulum_reference(g, kJ, 200.0, 10.0), e);
}

TEST(Adams, Prismatic) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  Expectation e;
  e.adams = {9.4e-5, 2.6e-5, 1e-14, 1e-14, 1e-14, 1e-14, 1e-14, 1e-14};
  e.loopsim = kLoopsim;
  run_and_compare({"Prismatic", "translational"}, "Prismatic_Case01", free_fall_reference(Vec3(2, 0, 0)), e);
}

TEST(Adams, Cylindrical) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  Expectation e;
  e.adams = {9.4e-5, 2.6e-5, 1e-14, 1e-14, 1e-14, 1e-14, 1e-14, 1e-14};
  e.loopsim = kLoopsim;
  run_and_compare({"Cylindrical", "cylindrical"}, "Cylindrical_Case01", free_fall_reference(Vec3(2, 0, 0)), e);
}

TEST(Adams, TransSpring) {
  LOOPSIM_REQUIRE_SHARED("adams-joints");
  // z̈ = −g − (k z + c ż)/m with k = 10 N/m, c = 0.5 N·s/m, from z = 0 at rest.
  const double k = 10.0, c = 0.5;
  const auto coords = integrate([&](double z, double zd) { return -kG - (k * z + c * zd) / kM; }, 0.0, kRows, kEvery);
  std::vector<Sample> ref;
  for (int i = 0; i < kRows; ++i) {
    Sample s;
    s.t = i * kEvery;
    s.pos = Vec3(0, 0, coords[i].x);
    s.vel = Vec3(0, 0, coords[i].xd);
    s.acc = Vec3(0, 0, coords[i].xdd);
    s.rforce = Vec3(0, 0, k * coords[i].x + c * coords[i].xd);  // the spring's force on the ground
    ref.push_back(s);
  }
  Expectation e;
  e.adams = {2.1e-6, 2.2e-6, 2.8e-6, 1e-14, 1e-14, 1e-14, 2.2e-5, 1e-14};
  e.loopsim = kLoopsim;
  CaseSetup cs{"TransSpring", ""};
  cs.spring_force = true;
  run_and_compare(cs, "TranSpring_Case01", ref, e);
}


// ---------------------------------------------------------------------------------------------
// Joint reactions against statics, a dynamic closed form and the balance of every body.

Scene gravity_scene(const std::string& model, double duration) {
  Scene s;
  s.file = "test.yaml";
  s.name = "test";
  s.model = model;
  s.duration = duration;
  s.effects = std::vector<std::string>{"gravity"};
  s.outputs.every = 0.05;
  return s;  // gravity (0, 0, −9.81)
}

constexpr double kG81 = 9.81;

TEST(Reactions, PendulumHeldHorizontalByItsJointCarriesTheWeightAndItsMoment) {
  // A vertical pivot axis at P = (0.3, −0.2, 0.5): the horizontal arm (2 kg, COM 1.5 m out along x)
  // cannot fall; the joint carries the weight and the moment m g L about the horizontal normal.
  const double m = 2.0, L = 1.5;
  const Model model = test::build(test::robot(R"(
  <link name="ground"/>
  <link name="arm"><inertial><origin xyz="1.5 0 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.4"/></inertial></link>
  <joint name="pivot" type="continuous"><parent link="ground"/><child link="arm"/>
    <origin xyz="0.3 -0.2 0.5"/><axis xyz="0 0 1"/></joint>
)"));
  const Scene s = gravity_scene("inline", 1.0);
  Simulation sim(model, s);
  const State st = sim.initial_state();
  const auto r = joint_reactions(model, sim.effects(), sim.redundant_rows(), {0}, 0.0, st.q, st.v, st.z).front();
  EXPECT_LT((r.point - Vec3(0.3, -0.2, 0.5)).norm(), 1e-12);
  // The force the ground exerts on the arm: the weight, upwards.
  EXPECT_LT((r.force - Vec3(0, 0, m * kG81)).norm(), 1e-9) << r.force.transpose();
  // Its moment about the pivot balances gravity's, (L x̂) × (−m g ẑ) = m g L ŷ.
  EXPECT_LT((r.torque - Vec3(0, -m * kG81 * L, 0)).norm(), 1e-9) << r.torque.transpose();
  VecX vdot, lambda;
  sim.dynamics().accelerations(0.0, st.q, st.v, st.z, vdot, lambda);
  EXPECT_LT(vdot.norm(), 1e-9) << "the arm is at rest";
}

TEST(Reactions, AHoldingLoadIsNotPartOfTheReaction) {
  // The example pendulum (1 kg, COM 1 m along x, axis y) held horizontal by a joint effort
  // −m g L about its axis: at rest; the joint carries the weight and no moment (a revolute
  // joint transmits none about its axis, and the load is an applied force, not a reaction).
  const std::string path = test::models("examples/pendulum.urdf");
  Diagnostics d;
  const Model model = load_model(path, {}, d);
  Scene s = gravity_scene(path, 1.0);
  LoadSpec load;
  load.joint = "pivot";
  load.effort = -1.0 * kG81 * 1.0;
  s.loads.push_back(load);
  Simulation sim(model, s);
  const State st = sim.initial_state();
  const auto r = joint_reactions(model, sim.effects(), sim.redundant_rows(), {0}, 0.0, st.q, st.v, st.z).front();
  EXPECT_LT((r.force - Vec3(0, 0, kG81)).norm(), 1e-9) << r.force.transpose();
  EXPECT_LT(r.torque.norm(), 1e-9) << r.torque.transpose();
  VecX vdot, lambda;
  sim.dynamics().accelerations(0.0, st.q, st.v, st.z, vdot, lambda);
  EXPECT_LT(vdot.norm(), 1e-9);
}

TEST(Reactions, PendulumAtTheBottomPullsWithWeightPlusCentripetalForce) {
  // Hanging straight down (θ = π/2 from the horizontal) and turning at ω: no tangential
  // acceleration, so the rod tension is m (g + ω² L), upwards on the bob, and there is no moment.
  const std::string path = test::models("examples/pendulum.urdf");
  Diagnostics d;
  const Model model = load_model(path, {}, d);
  const double m = 1.0, L = 1.0, w = 3.0;
  Scene s = gravity_scene(path, 1.0);
  s.initial["pivot"].position = M_PI / 2;
  s.initial["pivot"].velocity = w;
  Simulation sim(model, s);
  const State st = sim.initial_state();
  const auto r = joint_reactions(model, sim.effects(), sim.redundant_rows(), {0}, 0.0, st.q, st.v, st.z).front();
  EXPECT_LT((r.force - Vec3(0, 0, m * (kG81 + w * w * L))).norm(), 1e-9) << r.force.transpose();
  EXPECT_LT(r.torque.norm(), 1e-9) << r.torque.transpose();
}

// At every sample of a four-bar run (a planar loop written in 3D: three redundant rows switched
// off): the redundant rows carry nothing, every body's joint wrenches add up to its M v̇ − Q,
// and reactions.csv holds what the pure function gives at the same states.
TEST(Reactions, EveryBodyBalancesAndTheCsvHoldsThePureFunction) {
  Scene s = parse_scene_file(test::models("examples/four_bar.yaml"));
  s.duration = 2.0;
  s.outputs.all_reactions = true;
  Diagnostics d;
  const Model model = load_model(s.model, {}, d);
  Simulation sim(model, s);
  State st = sim.initial_state();
  ASSERT_FALSE(sim.redundant_rows().empty());
  const fs::path csv = fs::temp_directory_path() / ("loopsim_reactions_" + std::to_string(::getpid()) + ".csv");
  ReactionsCsv sink(sim, csv.string());
  ASSERT_EQ(sink.joints().size(), model.joints.size());
  struct Check : OutputSink {
    Simulation& sim;
    const Model& model;
    Dynamics dynamics;
    std::vector<std::vector<double>> rows;
    double worst_force = 0, worst_torque = 0, worst_redundant = 0, scale = 0;
    Check(Simulation& s) : sim(s), model(s.model()), dynamics(s.model(), s.effects(), LinearSolverKind::Augmented) {
      std::vector<char> active(model.ncn(), 1);
      for (int r : sim.redundant_rows()) active[r] = 0;
      dynamics.kkt().set_active_rows(active);
    }
    void sample(double t, const VecX& q, const VecX& v, const VecX& z) override {
      VecX vdot, lambda;
      dynamics.accelerations(t, q, v, z, vdot, lambda);
      for (int r : sim.redundant_rows()) worst_redundant = std::max(worst_redundant, std::abs(lambda(r)));
      std::vector<int> all;
      for (size_t j = 0; j < model.joints.size(); ++j) all.push_back(static_cast<int>(j));
      const auto R = joint_reactions(model, all, q, lambda);
      const auto R9 = joint_reactions(model, sim.effects(), sim.redundant_rows(), all, t, q, v, z);
      ConstraintWorkspace ws(model);
      VecX phi;
      evaluate_constraints(model, q, ws, phi, nullptr);
      const double violation = phi.cwiseAbs().maxCoeff();
      double force_sum = 0;
      for (const auto& x : R) force_sum += x.force.norm();
      std::vector<double> row{t};
      for (size_t j = 0; j < R.size(); ++j) {
        EXPECT_LT((R[j].force - R9[j].force).norm() + (R[j].torque - R9[j].torque).norm(), 1e-9);
        row.insert(row.end(), {R9[j].force.x(), R9[j].force.y(), R9[j].force.z(), R9[j].torque.x(), R9[j].torque.y(), R9[j].torque.z()});
      }
      rows.push_back(row);
      for (int b = 0; b < model.nb(); ++b) {
        const Transform X = body_pose(q, b);
        Vec3 F = Vec3::Zero(), T = Vec3::Zero();  // constraint wrench on b, about its COM, world
        for (size_t j = 0; j < R.size(); ++j) {
          const Joint& jt = model.joints[j];
          const Vec3 Tc = R[j].torque + (R[j].point - X.p).cross(R[j].force);
          if (jt.body_s == b) F += R[j].force, T += Tc;
          if (jt.body_p == b) F -= R[j].force, T -= Tc;
        }
        const Body& body = model.bodies[b];
        const Vec3 w = v.segment<3>(6 * b + 3), wd = vdot.segment<3>(6 * b + 3);
        const Vec3 F_expected = body.mass * (vdot.segment<3>(6 * b) - sim.effects().g);
        const Vec3 T_expected = X.R * (body.inertia * wd + w.cross(body.inertia * w));
        worst_force = std::max(worst_force, (F - F_expected).norm());
        // The moments of a point row's forces on its two bodies cancel only where the two points
        // coincide: at an interpolated sample they are apart by the position violation.
        worst_torque = std::max(worst_torque, (T - T_expected).norm() - violation * force_sum);
        scale = std::max(scale, F_expected.norm());
      }
    }
  } check(sim);
  ASSERT_TRUE(sim.run(st, {&sink, &check}).ok);
  EXPECT_EQ(check.worst_redundant, 0.0);
  EXPECT_GT(check.scale, 1.0);
  EXPECT_LT(check.worst_force, 1e-9 * check.scale) << check.worst_force;
  EXPECT_LT(check.worst_torque, 1e-9 * check.scale) << check.worst_torque;
  std::map<std::string, int> cols;
  const auto rows = read_csv(csv.string(), cols);
  fs::remove(csv);
  EXPECT_EQ(cols.size(), 1 + 6 * model.joints.size());
  EXPECT_EQ(cols.at("t"), 0);
  EXPECT_EQ(cols.at(model.joints[0].name + ".fx"), 1);
  EXPECT_EQ(cols.at(model.joints.back().name + ".tz"), static_cast<int>(6 * model.joints.size()));
  ASSERT_EQ(rows.size(), check.rows.size());
  double worst = 0;
  for (size_t k = 0; k < rows.size(); ++k)
    for (size_t c = 0; c < rows[k].size(); ++c) worst = std::max(worst, std::abs(rows[k][c] - check.rows[k][c]));
  EXPECT_LT(worst, 1e-9);
}

TEST(Reactions, AnUnknownJointIsAnInputErrorNamingIt) {
  const std::string path = test::models("examples/pendulum.urdf");
  Diagnostics d;
  const Model model = load_model(path, {}, d);
  Scene s = gravity_scene(path, 1.0);
  s.outputs.reactions = {"pivot", "elbow"};
  Simulation sim(model, s);
  sim.initial_state();
  try {
    ReactionsCsv sink(sim, (fs::temp_directory_path() / "loopsim_reactions_never.csv").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'elbow'"), std::string::npos) << e.what();
  }
  s.outputs.reactions = {"pivot"};
  EXPECT_EQ(reaction_joints(model, s.outputs), std::vector<int>{0});
  // `all`: the joints with rows; a floating joint (none) is left out.
  const Model free_body = load_model(test::models("benchmarks/adams/Spherical.urdf"), {}, d);
  OutputSettings all;
  all.all_reactions = true;
  const auto joints = reaction_joints(free_body, all);
  ASSERT_EQ(joints.size(), 1u);
  EXPECT_EQ(free_body.joints[joints[0]].name, "spherical");
}

}  // namespace
}  // namespace loopsim
