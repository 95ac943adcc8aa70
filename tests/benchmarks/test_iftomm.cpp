// The IFToMM multibody benchmark problems of models/benchmarks/ (README.md there) against their
// references: closed forms for the pendulum (Jacobi elliptic functions) and the N four-bar
// (the energy integral on the parallelogram branch, here by adaptive Gauss–Kronrod quadrature and
// Newton), the published Test-Set solution for Andrews' mechanism (plus an independent integration
// of the test set's own angle-coordinate equations), energy conservation for Bricard's linkage, and
// stiff-integrator behaviour for the flyball governor.
//
// Every reference here is computed by this file, independently of models/benchmarks/
// make_references.py (which wrote the CSV files the scenes declare); the first test requires the
// two to agree, so a wrong file cannot pass unnoticed.
//
// Runtime: the whole file ~9 s in Release on this machine (2 shared cores). Under the sanitizers
// (-O1, ASan + UBSan; LOOPSIM_SANITIZED) the pendulum's long run covers 200 s instead of
// 2000 s and the 40-window four-bar 4 s instead of 20 s, with the same bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "dynamics/constraints.hpp"
#include "dynamics/effects.hpp"
#include "parse/scene_yaml.hpp"
#include "parse/urdf.hpp"
#include "sim/simulation.hpp"
#include "test_util.hpp"

#if defined(LOOPSIM_SANITIZED)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

namespace loopsim {
namespace {

constexpr double kG = 9.81;
constexpr double kPi = 3.14159265358979323846;

// ------------------------------------------------------------------------------------------------
// Jacobi elliptic functions by the arithmetic-geometric mean (descending Landen transformation,
// Abramowitz & Stegun 16.4, 17.6; DLMF 19.8, 22.20(ii)), parameter m = k².
// ------------------------------------------------------------------------------------------------
struct Agm {
  std::vector<double> a, c;  // a_0.., c_0..
  double K = 0.0;            // complete elliptic integral of the first kind K(m)
};

Agm agm(double m) {
  Agm r;
  double a = 1.0, b = std::sqrt(1.0 - m), c = std::sqrt(m);
  r.a.push_back(a);
  r.c.push_back(c);
  // c_{n+1} = c_n² / (4 a_{n+1}): once c_n < 1e-15 a_n the remaining terms are below 1e-30.
  while (std::abs(c) > 1e-15 * a) {
    const double an = 0.5 * (a + b), bn = std::sqrt(a * b), cn = 0.5 * (a - b);
    a = an, b = bn, c = cn;
    r.a.push_back(a);
    r.c.push_back(c);
    if (r.a.size() > 40) throw std::runtime_error("AGM did not converge");
  }
  r.K = kPi / (2.0 * a);
  return r;
}

struct Jacobi {
  double sn, cn, dn, am;
};

// sn, cn, dn and the amplitude am(u | m). u is first reduced by whole half-periods 2K
// (am(u + 2K) = am(u) + π, sn and cn change sign), so large u cost no accuracy beyond the
// rounding of the reduction (|u| · 1e-16).
Jacobi jacobi(double u, double m, const Agm& g) {
  const double n = std::floor(u / (2.0 * g.K) + 0.5);
  const double ur = u - 2.0 * g.K * n;
  const int N = static_cast<int>(g.a.size()) - 1;
  double phi = std::ldexp(g.a[N] * ur, N);
  for (int i = N; i >= 1; --i) phi = 0.5 * (phi + std::asin(g.c[i] / g.a[i] * std::sin(phi)));
  const double s = std::sin(phi), c = std::cos(phi);
  const double sign = std::fmod(std::abs(n), 2.0) == 1.0 ? -1.0 : 1.0;
  // dn = √(1 − m sn²) ≥ √(1 − m): well conditioned everywhere (cn / cos(φ₁ − φ₀) is 0/0 at cn = 0).
  return {sign * s, sign * c, std::sqrt(1.0 - m * s * s), phi + kPi * n};
}

// ------------------------------------------------------------------------------------------------
// A01 pendulum: mass m on a rod l, an inertia J of the bob about its centre, released at rest
// horizontal, P1 = (l, 0), gravity −y. φ from the downward vertical: (m l² + J) φ̈ = −m g l sin φ,
// so with ω₀² = m g l / (m l² + J) and k = sin(φ₀/2) = 1/√2: sin(φ/2) = k sn(K − ω₀ t),
// cos(φ/2) = dn(K − ω₀ t); x = l sin φ = 2 l k sn dn, y = −l cos φ = −l (1 − 2 k² sn²);
// φ̇ = −2 ω₀ k cn.
// ------------------------------------------------------------------------------------------------
struct PendulumPoint {
  double x, y, vx, vy;
};

PendulumPoint pendulum_closed_form(double t, double J = 0.0, double m = 1.0, double l = 1.0) {
  static const Agm g = agm(0.5);
  const double k = std::sqrt(0.5), w0 = std::sqrt(m * kG * l / (m * l * l + J));
  const Jacobi f = jacobi(g.K - w0 * t, 0.5, g);
  const double sphi = 2.0 * k * f.sn * f.dn, cphi = 1.0 - 2.0 * 0.5 * f.sn * f.sn;
  const double phidot = -2.0 * w0 * k * f.cn;
  return {l * sphi, -l * cphi, l * cphi * phidot, l * sphi * phidot};
}

// ------------------------------------------------------------------------------------------------
// A02 N four-bar on the parallelogram branch: every crank at the angle θ about +z (tip of crank k
// at (k − sin θ, cos θ)), the couplers translating with the tips:
//   T = ½ J θ̇², J = (N+1)/3 + N  (uniform bars, m = L = 1: cranks about their pins, couplers at the tip speed)
//   V = g c cos θ,  c = (N+1)/2 + N  (crank COMs at ½, couplers at 1)
// Energy with θ̇(0) = −1: θ̇² = 1 + A sin²(θ/2), A = 4 g c / J; θ̇ never vanishes, the cranks turn
// over. With φ = −θ ≥ 0: t(φ) = ∫₀^φ dφ' / √(1 + A sin²(φ'/2)), a smooth periodic integrand,
// integrated by adaptive Gauss–Kronrod (7, 15) to 1e-15 per panel and inverted by Newton
// (dt/dφ = 1/φ̇): θ(t) to ~1e-14 rad. (make_references.py uses the equivalent closed form
// θ = π − 2 am(K + W t); the first test requires them to agree.)
// ------------------------------------------------------------------------------------------------
double gauss_kronrod_15(const std::function<double(double)>& f, double a, double b, double* err) {
  static const double xk[8] = {0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                               0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                               0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                               0.207784955007898467600689403773245, 0.000000000000000000000000000000000};
  static const double wk[8] = {0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                               0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                               0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                               0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
  static const double wg[4] = {0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                               0.381830050505118944950369775488975, 0.417959183673469387755102040816327};
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double fc = f(c);
  double k = wk[7] * fc, gs = wg[3] * fc;
  for (int j = 0; j < 7; ++j) {
    const double f1 = f(c - h * xk[j]), f2 = f(c + h * xk[j]);
    k += wk[j] * (f1 + f2);
    if (j % 2 == 1) gs += wg[j / 2] * (f1 + f2);
  }
  *err = std::abs((k - gs) * h);
  return k * h;
}

double adaptive_integral(const std::function<double(double)>& f, double a, double b, double tol, int depth = 0) {
  double err = 0.0;
  const double v = gauss_kronrod_15(f, a, b, &err);
  if (err <= tol || depth > 30) return v;
  const double m = 0.5 * (a + b);
  return adaptive_integral(f, a, m, 0.5 * tol, depth + 1) + adaptive_integral(f, m, b, 0.5 * tol, depth + 1);
}

struct FourBarExact {
  int N;
  double J, c, A, T_rev;  // T_rev: time of one full turn
  explicit FourBarExact(int n) : N(n), J((n + 1) / 3.0 + n), c((n + 1) / 2.0 + n), A(4.0 * kG * c / J) {
    T_rev = t_of_phi(2.0 * kPi);
  }
  double rate(double phi) const { return std::sqrt(1.0 + A * std::sin(0.5 * phi) * std::sin(0.5 * phi)); }  // φ̇
  double t_of_phi(double phi) const {
    return adaptive_integral([this](double p) { return 1.0 / rate(p); }, 0.0, phi, 1e-15);
  }
  // θ(t) and θ̇(t).
  std::pair<double, double> theta(double t) const {
    const double turns = std::floor(t / T_rev);
    const double tr = t - turns * T_rev;
    double phi = 2.0 * kPi * tr / T_rev;  // a good start: the rate varies by a factor √(1 + A) ≈ 7
    for (int it = 0; it < 50; ++it) {
      const double dphi = (tr - t_of_phi(phi)) * rate(phi);
      phi += dphi;
      if (std::abs(dphi) < 1e-15) break;
    }
    phi += 2.0 * kPi * turns;
    return {-phi, -rate(phi)};
  }
  // B0 = tip of crank 0: (x, y, vx, vy).
  std::array<double, 4> b0(double t) const {
    const auto [th, w] = theta(t);
    return {-std::sin(th), std::cos(th), -std::cos(th) * w, -std::sin(th) * w};
  }
};

// ------------------------------------------------------------------------------------------------
// Running scenes in-process.
// ------------------------------------------------------------------------------------------------
struct Recorder : OutputSink {
  std::vector<double> t;
  std::vector<VecX> q, v;
  void sample(double tt, const VecX& qq, const VecX& vv, const VecX&) override {
    t.push_back(tt);
    q.push_back(qq);
    v.push_back(vv);
  }
};

// A scene, its model and a run; the Simulation keeps references to both, so they live here.
struct Bench {
  Scene scene;
  Model model;
  std::unique_ptr<Simulation> sim;
  State initial;
  Bench(const std::string& name, const std::vector<std::string>& overrides = {})
      : Bench(test::models("benchmarks/" + name), overrides, 0) {}
  Bench(const std::string& path, const std::vector<std::string>& overrides, int)
      : scene(parse_scene_file(path, overrides)), model(load(scene.model)) {
    sim = std::make_unique<Simulation>(model, scene);
    initial = sim->initial_state();
  }
  static Model load(const std::string& path) {
    Diagnostics d;
    Model m = load_model(path, {}, d);
    return m;
  }
  RunResult run(Recorder* rec = nullptr) {
    State s = initial;
    std::vector<OutputSink*> sinks;
    if (rec) sinks.push_back(rec);
    last = s;
    RunResult r = sim->run(s, sinks);
    last = s;
    return r;
  }
  State last;  // the state where the last run stopped
  // A point given in a link's frame, world position and velocity (as points.csv writes it).
  std::pair<Vec3, Vec3> point(const VecX& q, const VecX& v, const std::string& link, const Vec3& xyz) const {
    const Link& l = model.links[model.find_link(link)];
    const Vec3 s = l.X_BL * xyz;
    if (l.body == kGround) return {s, Vec3::Zero()};
    const Transform X = body_pose(q, l.body);
    return {X * s, v.segment<3>(6 * l.body) + X.R * v.segment<3>(6 * l.body + 3).cross(s)};
  }
  double coordinate(const VecX& q, const std::string& joint, double reference) const {
    return joint_coordinate(model, model.find_joint(joint), q, reference);
  }
  double rate(const VecX& q, const VecX& v, const std::string& joint, double reference) const {
    return joint_coordinate_rates(model, model.find_joint(joint), q, v, reference).rate;
  }
};

bool finite(const VecX& x) { return x.allFinite(); }

// A CSV as make_references.py writes it: header "t,<columns>", rows of numbers.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(in, line);
  std::stringstream h(line);
  for (std::string cell; std::getline(h, cell, ',');) c.header.push_back(cell);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream s(line);
    std::vector<double> row;
    for (std::string cell; std::getline(s, cell, ',');) row.push_back(std::stod(cell));
    c.rows.push_back(std::move(row));
  }
  return c;
}

// ================================================================================================
// The reference files and the scenes that declare them
// ================================================================================================

TEST(IftommReferences, CsvFilesAgreeWithIndependentClosedForms) {
  // make_references.py (Python, Jacobi amplitude) against this file's Jacobi functions (pendulum)
  // and quadrature + Newton (four-bars). Both are accurate to ~1e-14; 1e-12 leaves room for the
  // %.17g round trip and the growth of the phase error with t (B0 speeds up to ~7 m/s).
  {
    const Scene s = parse_scene_file(test::models("benchmarks/pendulum.yaml"));
    ASSERT_TRUE(s.reference.has_value());
    EXPECT_EQ(s.reference->output, "points");
    EXPECT_EQ(s.reference->columns, (std::vector<std::string>{"P1.x", "P1.y"}));
    const Csv c = read_csv(s.reference->file);
    ASSERT_EQ(c.header, (std::vector<std::string>{"t", "P1.x", "P1.y"}));
    ASSERT_EQ(c.rows.size(), 1001u);
    double worst = 0;
    for (const auto& r : c.rows) {
      const PendulumPoint p = pendulum_closed_form(r[0]);
      worst = std::max({worst, std::abs(r[1] - p.x), std::abs(r[2] - p.y)});
    }
    std::cout << "pendulum_reference.csv vs C++ closed form: " << worst << "\n";
    EXPECT_LT(worst, 1e-12);
  }
  for (int n : {2, 40}) {
    SCOPED_TRACE(n);
    const Scene s = parse_scene_file(test::models("benchmarks/four_bar_" + std::to_string(n) + ".yaml"));
    ASSERT_TRUE(s.reference.has_value());
    EXPECT_EQ(s.reference->columns, (std::vector<std::string>{"B0.x", "B0.y", "B0.vx", "B0.vy"}));
    const Csv c = read_csv(s.reference->file);
    ASSERT_EQ(c.header, (std::vector<std::string>{"t", "B0.x", "B0.y", "B0.vx", "B0.vy"}));
    // Reference rows at the scene's output times: 10 s every 0.01 s (N = 2), 20 s every 0.05 s
    // (N = 40, the UDC spec's 400 output steps).
    EXPECT_EQ(c.rows.size(), static_cast<size_t>(std::lround(s.duration / s.outputs.every)) + 1);
    const FourBarExact ex(n);
    double worst = 0;
    for (const auto& r : c.rows) {
      const auto b = ex.b0(r[0]);
      for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(r[i + 1] - b[i]));
    }
    std::cout << "four_bar_" << n << "_reference.csv vs quadrature: " << worst << "\n";
    EXPECT_LT(worst, 1e-12);
  }
}

// ================================================================================================
// A01 pendulum
// ================================================================================================

// Largest |P1 − closed form| over the recorded rows, against the point mass (J = 0) and against
// the model's own J.
std::pair<double, double> pendulum_errors(const Bench& b, const Recorder& rec, double J) {
  double ideal = 0, own = 0;
  for (size_t k = 0; k < rec.t.size(); ++k) {
    const Vec3 p = b.point(rec.q[k], rec.v[k], "rod", Vec3(1, 0, 0)).first;
    const PendulumPoint a = pendulum_closed_form(rec.t[k]), o = pendulum_closed_form(rec.t[k], J);
    ideal = std::max({ideal, std::abs(p.x() - a.x), std::abs(p.y() - a.y)});
    own = std::max({own, std::abs(p.x() - o.x), std::abs(p.y() - o.y)});
  }
  return {ideal, own};
}

TEST(IftommPendulum, MatchesTheClosedFormOverTenSeconds) {
  Bench b("pendulum.yaml");
  const double J = b.model.bodies[0].inertia(2, 2);
  EXPECT_DOUBLE_EQ(J, 1e-9);
  Recorder rec;
  const RunResult r = b.run(&rec);
  ASSERT_TRUE(r.ok) << r.failure;
  const auto [ideal, own] = pendulum_errors(b, rec, J);
  std::cout << "pendulum 10 s (dopri5 1e-10): max |P1 - closed form| " << ideal << " (point mass), " << own
            << " (with J = 1e-9); " << r.stats.steps << " steps, " << r.stats.cpu_time_s << " s CPU\n";
  // Measured 6.4e-8 (point mass) at the scene's tolerance 1e-10. dopri5's global error here is
  // ~600 × its tolerance (1.6e-4, 3.0e-6, 4.1e-7, 6.4e-8 at 1e-6, 1e-8, 1e-9, 1e-10), on top of
  // J's period shift (≤ 2.2e-9 m/s · t = 2.2e-8 m at 10 s, pendulum.urdf): the tolerance promises
  // ~6e-8, and 5e-7 allows 8× for other platforms' rounding and step sequences. It is 2000× below
  // the benchmark's high-precision threshold 1e-3.
  EXPECT_LT(ideal, 5e-7);
  EXPECT_LT(own, 5e-7);
  EXPECT_LE(r.stats.max_position_violation, b.scene.solver.projection_tolerance);
  EXPECT_LE(r.stats.max_velocity_violation, b.scene.solver.projection_tolerance);
}

TEST(IftommPendulum, LongRunStaysOnTheManifoldAndInPhase) {
  // The UDC duration 2000 s (845 periods), 4000 output steps, dopri5 at 1e-10 and projection
  // tolerance 1e-10: 158 000 steps, ~1.5 s CPU in Release. (At 1e-9 the phase error reaches
  // 3.1e-3 m, above the benchmark's 1e-3; at 1e-11 it is 1.2e-5 m for 2.2 s.) Under the sanitizers
  // (≈10× slower) 200 s, same bounds.
  const double T = kSanitized ? 200.0 : 2000.0;
  const double ptol = 1e-10;
  Bench b("pendulum.yaml", {"duration=" + std::to_string(T), "solver.tolerance=1e-10",
                            "solver.projection_tolerance=1e-10", "outputs.every=0.5"});
  Recorder rec;
  const RunResult r = b.run(&rec);
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_TRUE(r.stats.energy_tracked);
  const auto [ideal, own] = pendulum_errors(b, rec, 1e-9);
  std::cout << "pendulum " << T << " s (dopri5 1e-10): max |P1 - closed form| " << ideal << " (point mass), " << own
            << " (with J); pi max " << r.stats.max_position_violation << " / " << r.stats.max_velocity_violation
            << "; energy drift " << r.stats.max_energy_drift << " J (final " << r.stats.energy_final << " J); "
            << r.stats.steps << " steps, " << r.stats.cpu_time_s << " s CPU\n";
  // The projections hold π ≤ the projection tolerance after every step (that is what Eq. 17/21
  // iterate to); a pendulum has no singular pose, so no row is ever released.
  EXPECT_LE(r.stats.max_position_violation, ptol);
  EXPECT_LE(r.stats.max_velocity_violation, ptol);
  EXPECT_EQ(r.stats.singular_steps, 0);
  // Energy: dopri5 is not symplectic, its energy error grows linearly in time; measured 2.3e-6 J
  // over 2000 s (of a swing with 9.81 J of kinetic energy at the bottom). Bound 2e-5 J.
  EXPECT_LT(r.stats.max_energy_drift, 2e-5);
  // Phase: the benchmark's high-precision bound on P1 is 1e-3 m; measured 2.3e-4 m at 2000 s.
  // The energy error shifts the period, so the phase error grows faster than linearly (t^1.5-2).
  EXPECT_LT(ideal, 1e-3);
}

// ================================================================================================
// A02 N four-bar
// ================================================================================================

// The largest errors of a recorded run against the parallelogram branch's closed form: B0's
// position and velocity, every crank's angle against θ(t), and the couplers' rotation (zero on the
// branch: they translate).
struct FourBarErrors {
  double pos = 0, vel = 0, theta = 0, coupler_turn = 0;
};

FourBarErrors four_bar_errors(const Bench& b, const Recorder& rec, int n) {
  const FourBarExact ex(n);
  FourBarErrors e;
  for (size_t k = 0; k < rec.t.size(); ++k) {
    const auto [th, w] = ex.theta(rec.t[k]);
    const auto [p, v] = b.point(rec.q[k], rec.v[k], "crank0", Vec3(0, 1, 0));
    const auto ref = ex.b0(rec.t[k]);
    e.pos = std::max({e.pos, std::abs(p.x() - ref[0]), std::abs(p.y() - ref[1])});
    e.vel = std::max({e.vel, std::abs(v.x() - ref[2]), std::abs(v.y() - ref[3])});
    // (names built by appending: g++ 12's -Wrestrict misfires on "A" + std::to_string(c))
    for (int c = 0; c <= n; ++c) {
      std::string crank = "A";
      crank += std::to_string(c);
      e.theta = std::max(e.theta, std::abs(b.coordinate(rec.q[k], crank, th) - th));
    }
    for (int c = 0; c < n; ++c) {
      std::string coupler = "coupler";
      coupler += std::to_string(c);
      const int body = b.model.links[b.model.find_link(coupler)].body;
      e.coupler_turn = std::max(e.coupler_turn, Eigen::AngleAxisd(body_quaternion(rec.q[k], body)).angle());
    }
  }
  return e;
}

void check_four_bar(int n, const std::vector<std::string>& overrides = {}) {
  Bench b("four_bar_" + std::to_string(n) + ".yaml", overrides);
  // The planar loops written in 3D: 3 redundant rows per loop, switched off.
  const auto& red = b.sim->redundant_rows();
  EXPECT_EQ(red.size(), static_cast<size_t>(3 * n));
  for (int row : red) EXPECT_NE(b.model.row_labels[row].find("loop 'C"), std::string::npos) << b.model.row_labels[row];
  Recorder rec;
  const RunResult r = b.run(&rec);
  ASSERT_TRUE(r.ok) << r.failure;
  const FourBarExact ex(n);
  const auto [e_pos, e_vel, e_theta, coupler_turn] = four_bar_errors(b, rec, n);
  const double turns = -ex.theta(b.scene.duration).first / (2 * kPi);
  std::cout << "four_bar_" << n << " (" << b.scene.duration << " s, " << turns << " turns, " << static_cast<int>(2 * turns + 0.5)
            << " singular passes): max |B0 - ref| " << e_pos << " m, " << e_vel << " m/s; max |crank angle - theta| "
            << e_theta << " rad; max coupler rotation " << coupler_turn << " rad; singular passages "
            << r.stats.singular_passages << " (" << r.stats.singular_steps << " steps, worst velocity pi "
            << r.stats.max_singular_velocity_violation << "); pi " << r.stats.max_position_violation << " / " << r.stats.max_velocity_violation
            << "; energy drift " << r.stats.max_energy_drift << " J; " << r.stats.steps << " steps, " << r.stats.cpu_time_s
            << " s CPU\n";
  // A turn takes 1.94 s (N = 2) or 1.97 s (N = 40): it must turn over, through the singular
  // horizontal positions twice per turn.
  EXPECT_GT(turns, 0.49 * b.scene.duration);
  // Measured at the scenes' dopri5 1e-9 / projection 1e-10: B0 8.6e-6 m/s (N = 2) and 3.6e-5 m/s
  // (N = 40) in velocity, positions ~10× less; the crank angles agree with θ(t) to the same order.
  // A switch to another branch at a singular pass would be an O(1) error; the bounds (10× the
  // measurements) sit far below that and far below the benchmark's 1e-3.
  const double bound = n == 2 ? 1e-4 : 4e-4;
  EXPECT_LT(e_pos, bound);
  EXPECT_LT(e_vel, bound);
  EXPECT_LT(e_theta, bound);
  EXPECT_LT(coupler_turn, 1e-6);  // exactly zero on the branch; measured ~1e-10
  // The projections converge at every step, singular passes included (the run is ok). Positions
  // enforce every row: π ≤ tolerance (+ its rounding floor, ~1e-14 here) after every step. Velocities
  // meet the tolerance except at steps next to a singular pose, where the rows that become dependent
  // are released (projection.hpp) and their rest is reported, not bounded by a factor: at most one
  // passage per singular pass. What the release must not do is move the mechanism off its branch or
  // off the closed form: that is what the error bounds above check (measured at the scenes'
  // settings: N = 2 no singular step; N = 40 8 passages, 79 steps, worst velocity π 1.6e-8).
  const double ptol = b.scene.solver.projection_tolerance;
  EXPECT_LE(r.stats.max_position_violation, 2 * ptol);
  EXPECT_LE(r.stats.singular_passages, static_cast<long>(2 * turns + 1));
  if (r.stats.singular_steps == 0) {
    EXPECT_LE(r.stats.max_velocity_violation, 2 * ptol);
  }
}

TEST(IftommFourBar, TwoWindowsStayOnTheParallelogramBranch) { check_four_bar(2); }
TEST(IftommFourBar, FortyWindowsStayOnTheParallelogramBranch) {
  // 20 s: ~3.5 s CPU plus ~3 s for the dense rank analysis of the 81-body model in Release; under
  // the sanitizers 4 s (2 turns, 4 singular passes) keeps the file usable.
  if (kSanitized)
    check_four_bar(40, {"duration=4"});
  else
    check_four_bar(40);
}

// ------------------------------------------------------------------------------------------------
// The hard-case matrix: the N four-bar for N = 1 … 100 across integrators, settings and both
// projection methods, each run through the first singular (horizontal) pose. tools/hard-cases runs
// the full matrix (10 s per N, projection tolerances 1e-6 and 1e-10, dopri5 to 1e-12, rk4 to
// h = 1e-4) and prints the table the README shows; the suite keeps the short version.
// ------------------------------------------------------------------------------------------------

// The URDF make_four_bar.py writes for any N (inertial data and kinematics only; the test below
// requires it to build the same model as the committed four_bar_2.urdf).
std::string four_bar_urdf(int n) {
  std::ostringstream o;
  o << "<robot name=\"four_bar_" << n << "\">\n  <link name=\"ground\"/>\n";
  auto link = [&](const std::string& name, const char* com, const char* ixx, const char* iyy) {
    o << "  <link name=\"" << name << "\"><inertial><origin xyz=\"" << com << "\"/><mass value=\"1\"/><inertia ixx=\"" << ixx
      << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << iyy << "\" iyz=\"0\" izz=\"0.08333333333333333\"/></inertial></link>\n";
  };
  for (int k = 0; k <= n; ++k) link("crank" + std::to_string(k), "0 0.5 0", "0.08333333333333333", "1e-06");
  for (int k = 0; k < n; ++k) link("coupler" + std::to_string(k), "0.5 0 0", "1e-06", "0.08333333333333333");
  for (int k = 0; k <= n; ++k)
    o << "  <joint name=\"A" << k << "\" type=\"continuous\"><parent link=\"ground\"/><child link=\"crank" << k
      << "\"/><origin xyz=\"" << k << " 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n";
  for (int k = 0; k < n; ++k)
    o << "  <joint name=\"B" << k << "\" type=\"continuous\"><parent link=\"crank" << k << "\"/><child link=\"coupler" << k
      << "\"/><origin xyz=\"0 1 0\"/><axis xyz=\"0 0 1\"/></joint>\n";
  for (int k = 0; k < n; ++k)
    o << "  <loop name=\"C" << k << "\" type=\"revolute\"><predecessor link=\"coupler" << k
      << "\"><origin xyz=\"1 0 0\"/></predecessor><successor link=\"crank" << k + 1
      << "\"><origin xyz=\"0 1 0\"/></successor><axis xyz=\"0 0 1\"/></loop>\n";
  o << "</robot>\n";
  return o.str();
}

// A scene for the generated N four-bar in a fresh folder: four_bar_2.yaml's initial state,
// gravity and output, without its reference (the errors are measured here against FourBarExact).
std::string four_bar_scene(int n) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("loopsim-four-bar-matrix-" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const std::string urdf = dir + "/four_bar_" + std::to_string(n) + ".urdf", scene = dir + "/four_bar_" + std::to_string(n) + ".yaml";
  std::ofstream(urdf) << four_bar_urdf(n);
  std::ofstream(scene) << "model: " << urdf << "\nduration: 1.0\ngravity: [0, -9.81, 0]\n"
                       << "initial:\n  joints: {A0: {velocity: -1.0}}\neffects: [gravity]\n"
                       << "solver: {method: mlp, integrator: dopri5, tolerance: 1.0e-8, step: 1.0e-3, projection_tolerance: 1.0e-10}\n"
                       << "outputs: {every: 0.01}\n";
  return scene;
}

TEST(IftommFourBar, GeneratedChainIsTheCommittedModel) {
  Bench file("four_bar_2.yaml");
  Bench gen(four_bar_scene(2), {}, 0);
  ASSERT_EQ(gen.model.nb(), file.model.nb());
  ASSERT_EQ(gen.model.ncn(), file.model.ncn());
  EXPECT_EQ(gen.sim->redundant_rows(), file.sim->redundant_rows());
  for (int b = 0; b < gen.model.nb(); ++b) {
    EXPECT_EQ(gen.model.bodies[b].mass, file.model.bodies[b].mass);
    EXPECT_EQ(gen.model.bodies[b].inertia, file.model.bodies[b].inertia);
  }
  // The same assembled initial state (both start exactly closed at the zero pose).
  EXPECT_EQ(gen.initial.q, file.initial.q);
  EXPECT_LT((gen.initial.v - file.initial.v).cwiseAbs().maxCoeff(), 1e-15);
}

struct MatrixCase {
  int n;
  const char* method;
};

class FourBarMatrix : public ::testing::TestWithParam<MatrixCase> {};

TEST_P(FourBarMatrix, EverySettingCrossesTheSingularPoseOnTheBranch) {
  const auto [n, method] = GetParam();
  const std::string scene = four_bar_scene(n);
  const FourBarExact ex(n);
  // Through the first horizontal (singular, DOF 1 -> N + 1) pose θ = −π/2 and 1 rad beyond it
  // (0.15 s at the pass's ~7 rad/s), rounded up to the 0.01 s output grid.
  const double t_pass = ex.t_of_phi(kPi / 2), T = std::ceil((t_pass + 0.15) / 0.01) * 0.01;
  char duration[32];
  std::snprintf(duration, sizeof duration, "duration=%.2f", T);
  struct Setting {
    const char* integrator;
    const char* key;
    double value;
  };
  const std::vector<Setting> settings = {{"dopri5", "tolerance", 1e-6}, {"dopri5", "tolerance", 1e-8},
                                         {"dopri5", "tolerance", 1e-10}, {"abm", "tolerance", 1e-6},
                                         {"abm", "tolerance", 1e-10},    {"rk4", "step", 1e-2},
                                         {"rk4", "step", 1e-3}};
  std::vector<double> err;
  for (const Setting& s : settings) {
    std::ostringstream value;
    value << s.value;
    const std::string label = std::string(s.integrator) + " " + s.key + " " + value.str();
    Bench b(scene,
            {duration, std::string("solver.method=") + method,
             std::string("solver.integrator=") + s.integrator, std::string("solver.") + s.key + "=" + value.str()},
            0);
    Recorder rec;
    const RunResult r = b.run(&rec);
    ASSERT_TRUE(r.ok) << label << ": " << r.failure;
    ASSERT_NEAR(rec.t.back(), T, 1e-9);
    const FourBarErrors e = four_bar_errors(b, rec, n);
    err.push_back(std::max(e.pos, e.vel));
    std::printf("N = %d %s %-22s through t = %.3f s (pass at %.3f s): |B0 - ref| %.1e m, %.1e m/s; crank angles %.1e rad; "
                "singular passages %ld (worst velocity pi %.1e); %ld steps\n",
                n, method, label.c_str(), T, t_pass, e.pos, e.vel, e.theta, r.stats.singular_passages,
                r.stats.max_singular_velocity_violation, r.stats.steps);
    // On the parallelogram branch: a switch to another branch at the pass is an O(1) error in the
    // crank angles and a rotation of the couplers; 1e-3 is the benchmark's own accuracy bound.
    EXPECT_LT(e.theta, 1e-3) << label;
    EXPECT_LT(e.coupler_turn, 1e-3) << label;
    // Every position projection meets its tolerance, at the singular pose too (every row is
    // enforced in Eq. 17); the rounding floor of these rows is ~1e-14, below the 1e-10 tolerance.
    EXPECT_LE(r.stats.max_position_violation, 2 * b.scene.solver.projection_tolerance) << label;
  }
  // The error follows the setting through the pass: four decades of tolerance buy at least two
  // decades of error (dopri5 and abm control the local error per step, the global error is
  // proportional to it within the factor that the steps' number changes, here < 10), and rk4
  // (order 4) gains at least two of its four decades from h = 1e-2 to 1e-3.
  EXPECT_LT(err[2], 1e-2 * err[0]) << "dopri5";
  EXPECT_LT(err[4], 1e-2 * err[3]) << "abm";
  EXPECT_LT(err[6], 1e-2 * err[5]) << "rk4";
}

// Under the sanitizers (5-10x slower, the same arithmetic) the chains up to N = 10.
std::vector<MatrixCase> matrix_cases() {
  std::vector<MatrixCase> c;
  for (int n : {1, 2, 10, 40, 100})
    if (!kSanitized || n <= 10)
      for (const char* m : {"mlp", "lp"}) c.push_back({n, m});
  return c;
}

INSTANTIATE_TEST_SUITE_P(Chains, FourBarMatrix, ::testing::ValuesIn(matrix_cases()), [](const auto& info) {
  return "N" + std::to_string(info.param.n) + "_" + info.param.method;
});

// ================================================================================================
// A03 Andrews' squeezing mechanism
// ================================================================================================

// The Test Set for IVP Solvers, problem andrews (andrews.f, subroutine andsoln): y(1..7) at
// t = 0.03 s, i.e. beta, Theta, gamma, Phi, delta, Omega, epsilon, and y(8..14) their rates.
constexpr std::array<double, 7> kAndrewsQ = {0.1581077119629904e+2,  -0.1575637105984298e+2, 0.4082224013073101e-1,
                                             -0.5347301163226948e+0, 0.5244099658805304e+0, 0.5347301163226948e+0,
                                             0.1048080741042263e+1};
constexpr std::array<double, 7> kAndrewsV = {0.1139920302151208e+4, -0.1424379294994111e+4, 0.1103291221937134e+2,
                                             0.1929337464421385e+2, 0.5735699284790808e+0,  -0.1929337464421385e+2,
                                             0.3231791658026955e+0};
const std::array<std::string, 7> kAndrewsJoints = {"beta", "Theta", "gamma", "Phi", "delta", "Omega", "epsilon"};

// The test set's own equations (andfunc: mass matrix, forces, constraint Jacobian; the index-1
// form with γ = −g_qq(v, v)) in the 7 angles, integrated by classical RK4 with a fixed step: an
// integration independent of loopsim's Cartesian model, to tell model errors from reference errors.
struct AndrewsAngles {
  static constexpr double m1 = 0.04325, m2 = 0.00365, m3 = 0.02373, m4 = 0.00706, m5 = 0.07050, m6 = 0.00706,
                          m7 = 0.05498, xa = -0.06934, ya = -0.00227, xb = -0.03635, yb = 0.03273, xc = 0.014,
                          yc = 0.072, c0 = 4530, i1 = 2.194e-6, i2 = 4.410e-7, i3 = 5.255e-6, i4 = 5.667e-7,
                          i5 = 1.169e-5, i6 = 5.667e-7, i7 = 1.912e-5, d = 0.028, da = 0.0115, e = 0.02,
                          ea = 0.01421, rr = 0.007, ra = 0.00092, l0 = 0.07785, ss = 0.035, sa = 0.01874,
                          sb = 0.01043, sc = 0.018, sd = 0.02, ta = 0.02308, tb = 0.00916, u = 0.04, ua = 0.01228,
                          ub = 0.00449, zf = 0.02, zt = 0.04, fa = 0.01421, mom = 0.033;
  using V7 = Eigen::Matrix<double, 7, 1>;
  static V7 acc(const V7& y, const V7& v) {
    using std::cos, std::sin;
    const double sibe = sin(y[0]), sith = sin(y[1]), siga = sin(y[2]), siph = sin(y[3]), side = sin(y[4]),
                 siom = sin(y[5]), siep = sin(y[6]), cobe = cos(y[0]), coth = cos(y[1]), coga = cos(y[2]),
                 coph = cos(y[3]), code = cos(y[4]), coom = cos(y[5]), coep = cos(y[6]);
    const double sibeth = sin(y[0] + y[1]), siphde = sin(y[3] + y[4]), siomep = sin(y[5] + y[6]);
    const double cobeth = cos(y[0] + y[1]), cophde = cos(y[3] + y[4]), coomep = cos(y[5] + y[6]);
    Eigen::Matrix<double, 7, 7> M = Eigen::Matrix<double, 7, 7>::Zero();
    M(0, 0) = m1 * ra * ra + m2 * (rr * rr - 2 * da * rr * coth + da * da) + i1 + i2;
    M(1, 0) = m2 * (da * da - da * rr * coth) + i2;
    M(1, 1) = m2 * da * da + i2;
    M(2, 2) = m3 * (sa * sa + sb * sb) + i3;
    M(3, 3) = m4 * (e - ea) * (e - ea) + i4;
    M(4, 3) = m4 * ((e - ea) * (e - ea) + zt * (e - ea) * siph) + i4;
    M(4, 4) = m4 * (zt * zt + 2 * zt * (e - ea) * siph + (e - ea) * (e - ea)) + m5 * (ta * ta + tb * tb) + i4 + i5;
    M(5, 5) = m6 * (zf - fa) * (zf - fa) + i6;
    M(6, 5) = m6 * ((zf - fa) * (zf - fa) - u * (zf - fa) * siom) + i6;
    M(6, 6) = m6 * ((zf - fa) * (zf - fa) - 2 * u * (zf - fa) * siom + u * u) + m7 * (ua * ua + ub * ub) + i6 + i7;
    for (int j = 1; j < 7; ++j)
      for (int i = 0; i < j; ++i) M(i, j) = M(j, i);
    const double xd = sd * coga + sc * siga + xb, yd = sd * siga - sc * coga + yb;
    const double L = std::hypot(xd - xc, yd - yc), F = -c0 * (L - l0) / L, fx = F * (xd - xc), fy = F * (yd - yc);
    V7 ff;
    ff << mom - m2 * da * rr * v[1] * (v[1] + 2 * v[0]) * sith, m2 * da * rr * v[0] * v[0] * sith,
        fx * (sc * coga - sd * siga) + fy * (sd * coga + sc * siga), m4 * zt * (e - ea) * v[4] * v[4] * coph,
        -m4 * zt * (e - ea) * v[3] * (v[3] + 2 * v[4]) * coph, -m6 * u * (zf - fa) * v[6] * v[6] * coom,
        m6 * u * (zf - fa) * v[5] * (v[5] + 2 * v[6]) * coom;
    Eigen::Matrix<double, 6, 7> G = Eigen::Matrix<double, 6, 7>::Zero();
    G(0, 0) = -rr * sibe + d * sibeth, G(0, 1) = d * sibeth, G(0, 2) = -ss * coga;
    G(1, 0) = rr * cobe - d * cobeth, G(1, 1) = -d * cobeth, G(1, 2) = -ss * siga;
    G(2, 0) = -rr * sibe + d * sibeth, G(2, 1) = d * sibeth, G(2, 3) = -e * cophde, G(2, 4) = -e * cophde + zt * side;
    G(3, 0) = rr * cobe - d * cobeth, G(3, 1) = -d * cobeth, G(3, 3) = -e * siphde, G(3, 4) = -e * siphde - zt * code;
    G(4, 0) = -rr * sibe + d * sibeth, G(4, 1) = d * sibeth, G(4, 5) = zf * siomep, G(4, 6) = zf * siomep - u * coep;
    G(5, 0) = rr * cobe - d * cobeth, G(5, 1) = -d * cobeth, G(5, 5) = -zf * coomep, G(5, 6) = -zf * coomep - u * siep;
    // g_qq(v, v): the velocity-only part of g̈.
    const double w1 = v[0] * v[0], w12 = (v[0] + v[1]) * (v[0] + v[1]), w3 = v[2] * v[2], w45 = (v[3] + v[4]) * (v[3] + v[4]),
                 w5 = v[4] * v[4], w67 = (v[5] + v[6]) * (v[5] + v[6]), w7 = v[6] * v[6];
    Eigen::Matrix<double, 6, 1> gqq;
    gqq << -rr * cobe * w1 + d * cobeth * w12 + ss * siga * w3, -rr * sibe * w1 + d * sibeth * w12 - ss * coga * w3,
        -rr * cobe * w1 + d * cobeth * w12 + e * siphde * w45 + zt * code * w5,
        -rr * sibe * w1 + d * sibeth * w12 - e * cophde * w45 + zt * side * w5,
        -rr * cobe * w1 + d * cobeth * w12 + zf * coomep * w67 + u * siep * w7,
        -rr * sibe * w1 + d * sibeth * w12 + zf * siomep * w67 - u * coep * w7;
    Eigen::Matrix<double, 13, 13> K = Eigen::Matrix<double, 13, 13>::Zero();
    K.topLeftCorner<7, 7>() = M;
    K.topRightCorner<7, 6>() = G.transpose();
    K.bottomLeftCorner<6, 7>() = G;
    Eigen::Matrix<double, 13, 1> rhs;
    rhs << ff, -gqq;
    const auto lu = K.partialPivLu();
    Eigen::Matrix<double, 13, 1> x = lu.solve(rhs);
    x += lu.solve(rhs - K * x);  // one step of refinement: the matrix mixes 1e-7 and 1e-2 entries
    return x.head<7>();
  }
  static std::pair<V7, V7> integrate(double T, double h) {
    V7 y, v = V7::Zero();
    y << -0.0617138900142764496358948458001, 0.0, 0.455279819163070380255912382449, 0.222668390165885884674473185609,
        0.487364979543842550225598953530, -0.222668390165885884674473185609, 1.23054744454982119249735015568;
    const int n = static_cast<int>(std::lround(T / h));
    for (int k = 0; k < n; ++k) {
      const V7 k1y = v, k1v = acc(y, v);
      const V7 k2y = v + h / 2 * k1v, k2v = acc(y + h / 2 * k1y, v + h / 2 * k1v);
      const V7 k3y = v + h / 2 * k2v, k3v = acc(y + h / 2 * k2y, v + h / 2 * k2v);
      const V7 k4y = v + h * k3v, k4v = acc(y + h * k3y, v + h * k3v);
      y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    return {y, v};
  }
};

TEST(IftommAndrews, MatchesTheTestSetSolutionAtThreeHundredthsOfASecond) {
  Bench b("andrews.yaml");
  // The initial joint coordinates are the test set's consistent angles (assembly moves nothing).
  const std::array<double, 7> q0 = {-0.0617138900142764496358948458001, 0.0, 0.455279819163070380255912382449,
                                    0.222668390165885884674473185609,  0.487364979543842550225598953530,
                                    -0.222668390165885884674473185609, 1.23054744454982119249735015568};
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(b.coordinate(b.initial.q, kAndrewsJoints[i], q0[i]), q0[i], 1e-14) << kAndrewsJoints[i];
  EXPECT_EQ(b.sim->redundant_rows().size(), 9u);  // three planar loops at E, 3 rows each
  Recorder rec;
  const RunResult r = b.run(&rec);
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_NEAR(rec.t.back(), 0.03, 1e-15);
  // Angles unwrapped along the output rows (beta turns 2.5 times), as joints.csv writes them.
  std::array<double, 7> q = q0, qd{};
  for (size_t k = 0; k < rec.t.size(); ++k)
    for (int i = 0; i < 7; ++i) q[i] = b.coordinate(rec.q[k], kAndrewsJoints[i], q[i]);
  for (int i = 0; i < 7; ++i) qd[i] = b.rate(rec.q.back(), rec.v.back(), kAndrewsJoints[i], q[i]);
  // The independent angle-coordinate integration (RK4, h = 2e-6 s: converged to ~1e-12 — h = 1e-6
  // and 5e-7 agree with it, and a long-double run, to that level).
  const auto [ya, va] = AndrewsAngles::integrate(0.03, 2e-6);
  double e_pub = 0, e_ind = 0, ev_pub = 0, ev_ind = 0, e_pub_ind = 0, ev_pub_ind = 0;
  for (int i = 0; i < 7; ++i) {
    e_pub = std::max(e_pub, std::abs(q[i] - kAndrewsQ[i]));
    e_ind = std::max(e_ind, std::abs(q[i] - ya[i]));
    e_pub_ind = std::max(e_pub_ind, std::abs(ya[i] - kAndrewsQ[i]));
    ev_pub = std::max(ev_pub, std::abs(qd[i] - kAndrewsV[i]) / std::max(1.0, std::abs(kAndrewsV[i])));
    ev_ind = std::max(ev_ind, std::abs(qd[i] - va[i]) / std::max(1.0, std::abs(va[i])));
    ev_pub_ind = std::max(ev_pub_ind, std::abs(va[i] - kAndrewsV[i]) / std::max(1.0, std::abs(va[i])));
  }
  std::cout << "andrews (dopri5 1e-10, projection 1e-13): max |angle - test set| " << e_pub << " rad, |angle - angle-coordinate RK4| "
            << e_ind << " rad (RK4 vs test set " << e_pub_ind << "); rates (relative) " << ev_pub << " / " << ev_ind << " (RK4 vs test set "
            << ev_pub_ind << "); "
            << r.stats.steps << " steps, " << r.stats.cpu_time_s << " s CPU\n";
  // The published values (16 digits) and a converged integration of the test set's own equations
  // differ by 1.4e-9 rad (Theta; 1.1e-9 beta) and 2.8e-8 (relative) in the rates: the published
  // solution is good to ~1e-10 relative in the angles. loopsim at the scene's tolerance 1e-10 is
  // 1.1e-9 rad from the published angles and 3.6e-10 rad from the converged solution; its rates
  // (up to 1424 rad/s) are 7.4e-9 (relative) from the converged ones. Bounds: 1e-8 rad against the
  // published angles (the tolerance's promise, ~1e-9, plus the reference's own 1.5e-9, with
  // margin), 5e-9 rad against the independent integration; rates 1e-7 and 5e-8 relative.
  EXPECT_LT(e_pub, 1e-8);
  EXPECT_LT(e_ind, 5e-9);
  EXPECT_LT(e_pub_ind, 3e-9);
  EXPECT_LT(ev_pub, 1e-7);
  EXPECT_LT(ev_ind, 5e-8);
  // Energy balance (MBS-BOS A03): T + V − E₀ − τ (β − β₀) = 0; the motor's work is 0.52 J here.
  const double E0 = kinetic_energy(b.model, b.initial.v) + potential_energy(b.model, b.sim->effects(), b.initial.q);
  const double E1 = kinetic_energy(b.model, b.last.v) + potential_energy(b.model, b.sim->effects(), b.last.q);
  const double balance = E1 - E0 - 0.033 * (q[0] - q0[0]);
  std::cout << "andrews energy balance: " << E1 << " - " << E0 << " - work " << 0.033 * (q[0] - q0[0]) << " = " << balance << " J\n";
  EXPECT_LT(std::abs(balance), 1e-8);  // measured ~1e-10 J (the angles are good to ~1e-9)
}

// ================================================================================================
// A04 Bricard mechanism
// ================================================================================================

TEST(IftommBricard, RedundantRowIsNamedAndEnergyIsConserved) {
  Bench b("bricard.yaml");
  // 30 rows on 30 coordinates, rank 29: exactly one row is redundant everywhere, the last row of
  // the closing loop (processing in model order, it depends on the 29 before it).
  const auto& red = b.sim->redundant_rows();
  ASSERT_EQ(red.size(), 1u);
  EXPECT_EQ(b.model.row_labels[red[0]], "loop 'P5' row 'g_p·h_s'");
  // The CLI names it the same way (when the executable is built: tests/CMakeLists.txt does not
  // make this test depend on it).
  if (std::filesystem::exists(LOOPSIM_EXE)) {
    const test::CliRun c = test::run_cli("check " + test::models("benchmarks/bricard.urdf"));
    EXPECT_EQ(c.status, 0) << c.err;
    EXPECT_NE(c.out.find("D.O.F. (rank of Phi_q) = 30 - 29 = 1"), std::string::npos) << c.out;
    EXPECT_NE(c.out.find("loop 'P5' row 'g_p·h_s'"), std::string::npos) << c.out;
  } else {
    std::cout << "loopsim executable " << LOOPSIM_EXE << " absent: the CLI check of bricard.urdf is skipped\n";
  }
  Recorder rec;
  const RunResult r = b.run(&rec);
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_TRUE(r.stats.energy_tracked);
  // Released at rest from the cube it is not in equilibrium: it folds, P0 reaching ~π at 2.5 s.
  double p0 = 0, p0max = 0;
  for (const VecX& q : rec.q) p0max = std::max(p0max, p0 = b.coordinate(q, "P0", p0));
  std::cout << "bricard 10 s: max P0 " << p0max << " rad; energy " << r.stats.energy_initial << " -> " << r.stats.energy_final
            << " J, max drift " << r.stats.max_energy_drift << " J; pi " << r.stats.max_position_violation << " / "
            << r.stats.max_velocity_violation << "; " << r.stats.steps << " steps, " << r.stats.cpu_time_s << " s CPU\n";
  EXPECT_GT(p0max, 3.0);
  EXPECT_LE(r.stats.max_position_violation, b.scene.solver.projection_tolerance);
  EXPECT_LE(r.stats.max_velocity_violation, b.scene.solver.projection_tolerance);
  // Energy error: dopri5's, ∝ tolerance (measured 3.7e-5, 4.5e-7, 4.6e-8, 4.8e-9 J at 1e-6, 1e-8,
  // 1e-9, 1e-10). At the scene's 1e-9 the bound is 1e-6 J (20× the measurement; 3e-8 of |E| =
  // 29.4 J, of the 7.4 J the linkage swings through).
  EXPECT_LT(r.stats.max_energy_drift, 1e-6);
}

// ================================================================================================
// A05 stiff flyball governor
// ================================================================================================

TEST(IftommFlyball, ImplicitTakesTheStiffStepAndExplicitOnesAreLimitedOrFailCleanly) {
  // 2 s (two governor oscillations, ~1 s each) instead of the scene's 10 s, to keep the file fast.
  const std::string T = "duration=2";
  double s_ref = 0;
  long dopri_steps = 0;
  {
    // dopri5 succeeds, but only with the small steps the spring modes (eigenvalues to ~-8e3 1/s)
    // allow: ~2100 steps per second at tolerance 1e-6, whatever the accuracy asked (measured 4263
    // steps for these 2 s; 9452 at 1e-8). Its s(2 s) is 1.7e-10 from the 1e-8 run (and over 10 s
    // 2e-9 from the converged value, README.md): the run serves as the comparison here.
    Bench b("flyball.yaml", {T, "solver.integrator=dopri5", "solver.tolerance=1e-6"});
    Recorder rec;
    const RunResult r = b.run(&rec);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_TRUE(finite(b.last.q) && finite(b.last.v));
    s_ref = b.coordinate(b.last.q, "s", 0.5);
    dopri_steps = r.stats.steps;
    std::cout << "flyball 2 s dopri5 1e-6: " << r.stats.steps << " steps (" << r.stats.rejected_steps << " rejected), "
              << r.stats.cpu_time_s << " s CPU, s(2) = " << s_ref << "\n";
    // Stability, not accuracy, sets the step (|hλ| below dopri5's ~3.3): more than three times the
    // implicit method's 1000 steps.
    EXPECT_GT(r.stats.steps, 3000);
  }
  {
    Bench b("flyball.yaml", {T});
    EXPECT_EQ(b.scene.solver.integrator, IntegratorKind::Implicit);
    EXPECT_DOUBLE_EQ(b.scene.solver.step, 2e-3);
    Recorder rec;
    const RunResult r = b.run(&rec);
    ASSERT_TRUE(r.ok) << r.failure;
    double smin = 1e9, smax = -1e9, dev = 0;
    for (const VecX& q : rec.q) {
      ASSERT_TRUE(finite(q));
      const double s = b.coordinate(q, "s", 0.5);
      smin = std::min(smin, s), smax = std::max(smax, s);
    }
    dev = std::abs(b.coordinate(b.last.q, "s", 0.5) - s_ref);
    std::cout << "flyball 2 s implicit h = 2e-3: " << r.stats.steps << " steps, " << r.stats.cpu_time_s << " s CPU; s in ["
              << smin << ", " << smax << "]; |s(2) - dopri5| = " << dev << " m (dopri5 took " << dopri_steps << " steps)\n";
    EXPECT_EQ(r.stats.steps, 1000);
    // Bounded: the slider oscillates between its start and ~0.74 m (the rods rise towards the
    // horizontal and fall back); 0.45-0.8 m holds it with room and excludes a blow-up.
    EXPECT_GT(smin, 0.45);
    EXPECT_LT(smax, 0.8);
    // The 3rd-order SDIRK at ~10× dopri5's step: measured 2.2e-5 m at 2 s (1.1e-4 m at 10 s).
    EXPECT_LT(dev, 5e-4);
  }
  {
    // rk4 at the implicit step is unstable: with λ ≈ −8.1e3 1/s, hλ = −16 and |R(hλ)| ≈ 2e3 per
    // step (rk4 is stable only for |hλ| ≲ 2.8), so the state blows up within a few steps and the
    // run must stop with one line naming the time, not return garbage.
    Bench b("flyball.yaml", {T, "solver.integrator=rk4"});
    const RunResult r = b.run();
    std::cout << "flyball rk4 h = 2e-3: ok = " << r.ok << ", t_end = " << r.t_end << ", failure: " << r.failure << "\n";
    if (r.ok) {
      EXPECT_TRUE(finite(b.last.q) && finite(b.last.v)) << "an ok run must have a finite state";
    } else {
      EXPECT_LT(r.t_end, 2.0);
      EXPECT_NE(r.failure.find("t = "), std::string::npos) << r.failure;
      EXPECT_EQ(r.failure.find('\n'), std::string::npos) << "one line";
    }
    EXPECT_FALSE(r.ok) << "measured: fails at t = 0.006 s";
  }
}

}  // namespace
}  // namespace loopsim
