// Tyre force laws against the published figures of vehicle-data §8 (TMeasy cornering stiffness,
// PAC2002 coefficients) and their own defining properties (odd symmetry, sign, slope at α = 0,
// friction bound, sliding value, continuity); ISO 7401 step metrics against analytic first- and
// second-order step responses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "vehicle/iso7401.hpp"
#include "vehicle/tire_models.hpp"

namespace loopsim {
namespace {

constexpr TireModel kModels[] = {TireModel::Linear, TireModel::Bilinear, TireModel::Fiala, TireModel::Pacejka, TireModel::UA};
constexpr double kFzFront = 4243.0;  // static front wheel load, vehicle-data §8.1

// E90 front TMeasy stiffness (§8.4), friction near the TMeasy peak (§8.1: μ_peak ≈ 1.1), the Fiala
// values suggested for this car (§8.2/8.3) and the Chrono Sedan PAC2002 set (§8.5, shifts zeroed).
TireParams front() {
  TireParams p;
  p.nominal_load = 3089.1;
  p.c1 = 87137;
  p.c2 = 157052;
  p.mu = 1.1;
  p.umax = 1.0;
  p.umin = 0.8;
  p.cslip = 156000;
  p.width = 0.225;
  p.has_pacejka = true;
  p.fz0 = 4850 * 0.81;
  p.pcy1 = 1.3507;
  p.pdy1 = 1.0489;
  p.pdy2 = -0.18033;
  p.pey1 = -0.00747;
  p.pey2 = -0.00632;
  p.pky1 = -21.92;
  p.pky2 = 2.0012;
  p.ua_calpha = 115000;  // the UA set of §8.3 (front)
  p.ua_cslip = 156000;
  p.ua_umax = 1.0;
  p.ua_umin = 0.8;
  p.ua_relaxation = 0.6;
  return p;
}

// Largest friction coefficient each law can reach: μ, U_max, μ_y = D/F_z; the linear law has none.
double mu_peak(TireModel m, const TireParams& p, double fz) {
  switch (m) {
    case TireModel::Bilinear: return p.mu;
    case TireModel::Fiala: return std::max(p.umax, p.umin);
    case TireModel::Pacejka: return p.pdy1 + p.pdy2 * (fz - p.fz0) / p.fz0;
    case TireModel::UA: return std::max(p.ua_umax, p.ua_umin);
    default: return std::numeric_limits<double>::infinity();
  }
}

std::vector<double> slip_angles() {  // −1.5 … 1.5 rad, finer near 0, 0 itself included
  std::vector<double> a;
  for (int k = -300; k <= 300; ++k) a.push_back(1.5 * std::pow(k / 300.0, 3));
  return a;
}

TEST(TireModels, NamesRoundTrip) {
  for (TireModel m : kModels) EXPECT_TRUE(tire_model_from_string(to_string(m)) == m) << to_string(m);
  EXPECT_EQ(to_string(TireModel::Fiala), "fiala");
  EXPECT_FALSE(tire_model_from_string("magic").has_value());
  EXPECT_FALSE(tire_model_from_string("").has_value());
}

TEST(TireModels, TMeasyRuleMatchesThePublishedStiffnesses) {
  TireParams f = front();
  // §8.1 publishes 115 270 and 101 550 N/rad, rounded to 10 N/rad: ±5 N/rad.
  EXPECT_NEAR(tmeasy_cornering_stiffness(f, kFzFront), 115270, 5.0);
  TireParams r = f;
  r.nominal_load = 3285.2;
  r.c1 = 84164;
  r.c2 = 153729;
  EXPECT_NEAR(tmeasy_cornering_stiffness(r, 4045.0), 101550, 5.0);
  // The rule is defined by C_α(p_n) = c₁ and C_α(2p_n) = c₂: equal up to rounding (a few ulps).
  for (const TireParams& p : {f, r}) {
    EXPECT_DOUBLE_EQ(tmeasy_cornering_stiffness(p, p.nominal_load), p.c1);
    EXPECT_DOUBLE_EQ(tmeasy_cornering_stiffness(p, 2 * p.nominal_load), p.c2);
    for (TireModel m : {TireModel::Linear, TireModel::Bilinear, TireModel::Fiala})
      EXPECT_EQ(cornering_stiffness(m, p, kFzFront), tmeasy_cornering_stiffness(p, kFzFront));
  }
}

TEST(TireModels, Pac2002MatchesThePublishedCoefficients) {
  const TireParams p = front();
  const double fz = kFzFront;
  // K_y ≈ 72 000 N/rad (§8.5), 3 significant digits: ±500 N/rad.
  EXPECT_NEAR(cornering_stiffness(TireModel::Pacejka, p, fz), 72000, 500);
  // D ≈ 4 389 N, rounded to 1 N: ±0.5 N. The peak of |F_y| over α is D (sin reaches 1 since C > 1);
  // a grid of 2·10⁻⁵ rad puts the sampled peak within ½K(Δα)²-type error of D, far below 0.5 N.
  double peak = 0.0, alpha_peak = 0.0;
  for (int k = 1; k <= 50000; ++k) {
    const double a = 2e-5 * k, fy = std::abs(tire_force(TireModel::Pacejka, p, fz, a).fy);
    if (fy > peak) peak = fy, alpha_peak = a;
  }
  EXPECT_NEAR(peak, 4389, 0.5);
  // B ≈ 12.1 /rad, 3 significant digits: ±0.05. Recover B from the peak position:
  // C atan(Bα − E(Bα − atan Bα)) = π/2 at the peak, solved for x = Bα by bisection.
  const double C = p.pcy1, dfz = (fz - p.fz0) / p.fz0, E = p.pey1 + p.pey2 * dfz;
  double lo = 0, hi = 100;
  for (int i = 0; i < 200; ++i) {
    const double x = 0.5 * (lo + hi);
    (C * std::atan(x - E * (x - std::atan(x))) < std::numbers::pi / 2 ? lo : hi) = x;
  }
  // The grid step 2e-5 rad on α_peak ≈ 0.19 rad is 1e-4 relative: far inside ±0.05 on 12.1.
  EXPECT_NEAR(lo / alpha_peak, 12.1, 0.05);
  // ISO sign, whatever the sign of PKY1 in the file (negative there): F_y = −K_y α.
  EXPECT_LT(tire_force(TireModel::Pacejka, p, fz, 0.01).fy, 0.0);
  TireParams flipped = p;
  flipped.pky1 = -p.pky1;
  EXPECT_EQ(tire_force(TireModel::Pacejka, flipped, fz, 0.01).fy, tire_force(TireModel::Pacejka, p, fz, 0.01).fy);
}

TEST(TireModels, PacejkaWithoutParametersThrows) {
  TireParams p = front();
  p.has_pacejka = false;
  EXPECT_THROW(tire_force(TireModel::Pacejka, p, kFzFront, 0.01), std::invalid_argument);
  EXPECT_THROW(cornering_stiffness(TireModel::Pacejka, p, kFzFront), std::invalid_argument);
}

TEST(TireModels, OddSignedAndBoundedForEveryModel) {
  const TireParams p = front();
  for (TireModel m : kModels) {
    const double bound = mu_peak(m, p, kFzFront) * kFzFront;
    for (double a : slip_angles()) {
      const TireForce f = tire_force(m, p, kFzFront, a), g = tire_force(m, p, kFzFront, -a);
      // Computed from |α| and then signed: symmetric to the last bit.
      EXPECT_EQ(g.fy, -f.fy) << to_string(m) << " α = " << a;
      EXPECT_EQ(g.mz, -f.mz) << to_string(m) << " α = " << a;
      EXPECT_LE(f.fy * a, 0.0) << to_string(m) << " α = " << a;
      // Friction bound; 1e-12 relative covers rounding in μF_z(1 − H³) and D sin(·).
      EXPECT_LE(std::abs(f.fy), bound * (1 + 1e-12)) << to_string(m) << " α = " << a;
    }
  }
}

TEST(TireModels, SlopeAtZeroIsTheCorneringStiffness) {
  const TireParams p = front();
  const double h = 1e-7;
  for (TireModel m : kModels) {
    const double C = cornering_stiffness(m, p, kFzFront);
    ASSERT_GT(C, 0.0) << to_string(m);
    const double slope = -(tire_force(m, p, kFzFront, h).fy - tire_force(m, p, kFzFront, -h).fy) / (2 * h);
    // Linear, bilinear: exact up to rounding of F_y (1e-12 relative). Pacejka is smooth and odd:
    // central-difference error ~(Bh)² ≈ 1e-12, plus rounding; 1e-9. Fiala has an α|α| term (the
    // brush's 3x² term), so its error is first order, C_α h/(3 U_max F_z) ≈ 1e-6; twice that. UA
    // is the same brush in pure slip (K_α for C_α).
    const bool brush = m == TireModel::Fiala || m == TireModel::UA;
    const double tol = brush ? 2 * C * h / (3 * p.umax * kFzFront) : (m == TireModel::Pacejka ? 1e-9 : 1e-12);
    EXPECT_NEAR(slope / C, 1.0, tol) << to_string(m);
  }
}

TEST(TireModels, SaturationValues) {
  const TireParams p = front();
  const double a = 0.5, fz = kFzFront;
  // Bilinear: μF_z exactly once C_α|α| exceeds it.
  EXPECT_DOUBLE_EQ(tire_force(TireModel::Bilinear, p, fz, a).fy, -p.mu * fz);
  // Fiala: sliding at μ = U_max − (U_max − U_min)·min(1, tan α) (α = 0.5 > α_crit ≈ 0.1); rounding only.
  const double mu = p.umax - (p.umax - p.umin) * std::min(1.0, std::tan(a));
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, a).fy, -mu * fz, 1e-9 * fz);
  EXPECT_EQ(tire_force(TireModel::Fiala, p, fz, a).mz, 0.0);
  // Beyond tan α = 1 the friction is U_min.
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, 1.0).fy, -p.umin * fz, 1e-9 * fz);
}

TEST(TireModels, BilinearSecondSlope) {
  TireParams p = front();
  const double fz = kFzFront, C = tmeasy_cornering_stiffness(p, fz);
  // §8.1's break point α₁ ≈ 0.6·α_peak ≈ 0.076 rad gives C_α α₁ ≈ 8.7 kN, above μF_z ≈ 4.7 kN, so
  // the cap comes first and the second slope never shows; a small α₁ makes it visible.
  p.alpha1 = 0.01;
  p.slope2 = 0.2 * C;
  const double a1 = p.alpha1, eps = 1e-9;
  // Continuous at α₁: slopes ≤ C, so ±1e-9 rad moves F_y by ≤ 2C·1e-9 ≈ 2e-4 N.
  EXPECT_NEAR(tire_force(TireModel::Bilinear, p, fz, a1 - eps).fy, tire_force(TireModel::Bilinear, p, fz, a1 + eps).fy, 2 * C * eps);
  // On the second slope, below the cap; rounding only (1e-12 relative).
  const double a = 0.03, expect = C * a1 + p.slope2 * (a - a1);
  ASSERT_LT(expect, p.mu * fz);
  EXPECT_NEAR(tire_force(TireModel::Bilinear, p, fz, a).fy, -expect, 1e-12 * expect);
  EXPECT_NEAR(tire_force(TireModel::Bilinear, p, fz, -a).fy, expect, 1e-12 * expect);
  // Then capped at μF_z (exactly: the cap is the value itself).
  EXPECT_DOUBLE_EQ(tire_force(TireModel::Bilinear, p, fz, 0.4).fy, -p.mu * fz);
}

TEST(TireModels, FialaIsContinuousAtTheCriticalSlipAngle) {
  const TireParams p = front();
  const double fz = kFzFront, C = tmeasy_cornering_stiffness(p, fz);
  // H = 0 where C tan α = 3μ(α)F_z with μ = U_max − (U_max − U_min) tan α (tan α < 1, κ = 0):
  // tan α_crit = 3F_z U_max / (C + 3F_z (U_max − U_min)).
  const double tc = 3 * fz * p.umax / (C + 3 * fz * (p.umax - p.umin));
  ASSERT_LT(tc, 1.0);
  const double ac = std::atan(tc), mu_c = p.umax - (p.umax - p.umin) * tc, d = 1e-10;
  const double left = tire_force(TireModel::Fiala, p, fz, ac - d).fy, right = tire_force(TireModel::Fiala, p, fz, ac + d).fy;
  // Near α_crit the slope is at most F_z(U_max − U_min)sec²α ≈ 860 N/rad (sliding side; the brush
  // side's slope → 0 with H²), so the one-sided values are within ~1e-7 N of −μ(α_crit)F_z; 1e-6 N.
  EXPECT_NEAR(left, -mu_c * fz, 1e-6);
  EXPECT_NEAR(right, -mu_c * fz, 1e-6);
  EXPECT_NEAR(left, right, 1e-6);
  // The aligning moment vanishes there too (∝ H³): |M_z| ≤ μF_z w (3C_α d/(3μF_z))³-ish, tiny.
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, ac - d).mz, 0.0, 1e-12);
}

TEST(TireModels, FialaAligningMoment) {
  const TireParams p = front();
  const double fz = kFzFront, C = tmeasy_cornering_stiffness(p, fz);
  const double ac = std::atan(3 * fz * p.umax / (C + 3 * fz * (p.umax - p.umin)));
  EXPECT_EQ(tire_force(TireModel::Fiala, p, fz, 0.0).mz, 0.0);
  for (double a : {1.01 * ac, 0.5, 1.2}) EXPECT_EQ(tire_force(TireModel::Fiala, p, fz, a).mz, 0.0);
  for (int k = 1; k < 100; ++k) {
    const double a = ac * k / 100.0;
    const double mz = tire_force(TireModel::Fiala, p, fz, a).mz;
    EXPECT_GT(mz, 0.0) << "α = " << a;
    EXPECT_LT(tire_force(TireModel::Fiala, p, fz, -a).mz, 0.0) << "α = " << -a;
    // (1 − H)H³ ≤ 27/256 (its maximum, at H = 3/4) and μ ≤ U_max; 1e-12 relative for rounding.
    EXPECT_LE(mz, p.umax * fz * p.width * 27.0 / 256.0 * (1 + 1e-12)) << "α = " << a;
  }
}

TEST(TireModels, FialaLongitudinalForce) {
  const TireParams p = front();
  const double fz = kFzFront;
  // Slope C_s at κ = 0: F_x = C_s κ exactly on the linear branch (μ here changes only its extent).
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, 0.0, 1e-4).fx, p.cslip * 1e-4, 1e-9);
  EXPECT_EQ(tire_force(TireModel::Fiala, p, fz, 0.0, -1e-4).fx, -tire_force(TireModel::Fiala, p, fz, 0.0, 1e-4).fx);
  // Continuous at κ_crit = μF_z/(2C_s) with μ(κ) = U_max − (U_max − U_min)κ: solve for κ_crit.
  const double kc = p.umax * fz / (2 * p.cslip + fz * (p.umax - p.umin)), mu_c = p.umax - (p.umax - p.umin) * kc;
  const double d = 1e-10;
  // Both sides → μF_z/2; slope there ≤ C_s + F_z(U_max − U_min) ≈ 1.6e5 N, times d: 1.6e-5 N.
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, 0.0, kc - d).fx, 0.5 * mu_c * fz, 1e-4);
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, 0.0, kc + d).fx, 0.5 * mu_c * fz, 1e-4);
  // Full slip: μ = U_min and F_x = μF_z − (μF_z)²/(4C_s).
  const double muFz = p.umin * fz;
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, 0.0, 1.0).fx, muFz - muFz * muFz / (4 * p.cslip), 1e-9 * muFz);
  // Combined slip lowers the sliding lateral force: μ from √(κ² + tan²α).
  const double a = 0.3, k = 0.2, mu = p.umax - (p.umax - p.umin) * std::hypot(k, std::tan(a));
  EXPECT_NEAR(tire_force(TireModel::Fiala, p, fz, a, k).fy, -mu * fz, 1e-9 * fz);
}

// UA (§8.3). The law is coded in the adhesion-length form F = K S l_n² + μF_z(1 − 3l_n² + 2l_n³);
// these tests hold it to the brush's closed form μF_z(1 − l³) in pure slip, to its slopes and
// limits, and to the slip definitions of RecurDyn 41.2.2 (S_s in braking and traction, S_α).
double ua_pure(double K, double S, double mu, double fz) {  // |F| of the brush for one slip S ≥ 0
  const double l = 1.0 - K * S / (3.0 * mu * fz);
  return l > 0.0 ? mu * fz * (1.0 - l * l * l) : mu * fz;
}

TEST(TireModels, UaPureSlipIsTheBrushClosedForm) {
  const TireParams p = front();
  const double fz = kFzFront;
  for (double a : slip_angles()) {
    const double S = std::abs(std::tan(a)), mu = p.ua_umax - (p.ua_umax - p.ua_umin) * std::min(1.0, S);
    const double expected = -(a > 0 ? 1 : a < 0 ? -1 : 0) * ua_pure(p.ua_calpha, S, mu, fz);
    // Two algebraically equal forms of O(F_z) values: rounding, 1e-12 relative.
    EXPECT_NEAR(tire_force(TireModel::UA, p, fz, a).fy, expected, 1e-12 * fz) << "α = " << a;
    EXPECT_EQ(tire_force(TireModel::UA, p, fz, a).fx, 0.0);
    EXPECT_EQ(tire_force(TireModel::UA, p, fz, a).mz, 0.0);  // the §8.3 equations give no M_z
  }
  for (int i = -200; i <= 200; ++i) {
    const double k = 0.95 * i / 200.0;  // κ ∈ [−0.95, 0.95]
    // RecurDyn's slip: braking |κ|, traction κ/(1 + κ) (s = (V − ΩR)/(ΩR) with ΩR = V(1 + κ)).
    const double S = k < 0 ? -k : k / (1 + k), mu = p.ua_umax - (p.ua_umax - p.ua_umin) * S;
    const double expected = (k > 0 ? 1 : k < 0 ? -1 : 0) * ua_pure(p.ua_cslip, S, mu, fz);
    EXPECT_NEAR(tire_force(TireModel::UA, p, fz, 0.0, k).fx, expected, 1e-12 * fz) << "κ = " << k;
    EXPECT_EQ(tire_force(TireModel::UA, p, fz, 0.0, k).fy, 0.0);
  }
  // Locked wheel (κ = −1): full slip, μ = U_min, F_x = −U_min F_z.
  EXPECT_NEAR(tire_force(TireModel::UA, p, fz, 0.0, -1.0).fx, -p.ua_umin * fz, 1e-12 * fz);
}

TEST(TireModels, UaSlopesAtZeroSlipAreTheStiffnesses) {
  const TireParams p = front();
  const double fz = kFzFront, h = 1e-7;
  // Central differences of the brush: first-order error K h/(3 U_max F_z) (the x² term), twice it.
  const double dfy = -(tire_force(TireModel::UA, p, fz, h).fy - tire_force(TireModel::UA, p, fz, -h).fy) / (2 * h);
  EXPECT_NEAR(dfy / p.ua_calpha, 1.0, 2 * p.ua_calpha * h / (3 * p.ua_umax * fz));
  EXPECT_DOUBLE_EQ(cornering_stiffness(TireModel::UA, p, fz), p.ua_calpha);
  // Traction and braking sides separately (S_s = κ/(1+κ) and |κ| both have slope 1 at 0): one-sided
  // differences, error K_s h/(3 U_max F_z) from the brush plus h from κ/(1 + κ); 2 (that + h).
  const double tol = 2 * (p.ua_cslip * h / (3 * p.ua_umax * fz) + h);
  EXPECT_NEAR(tire_force(TireModel::UA, p, fz, 0.0, h).fx / h / p.ua_cslip, 1.0, tol);
  EXPECT_NEAR(tire_force(TireModel::UA, p, fz, 0.0, -h).fx / -h / p.ua_cslip, 1.0, tol);
}

TEST(TireModels, UaCombinedSlipStaysInTheFrictionCircleAndSaturatesAlongTheSlip) {
  const TireParams p = front();
  const double fz = kFzFront;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      const double k = 0.9 * i / 20.0, a = 0.6 * j / 20.0;
      const TireForce f = tire_force(TireModel::UA, p, fz, a, k);
      const double Ss = k < 0 ? -k : k / (1 + k), Sa = (k > 0 ? 1 - Ss : 1.0) * std::abs(std::tan(a));
      const double mu = p.ua_umax - (p.ua_umax - p.ua_umin) * std::min(1.0, std::hypot(Ss, Sa));
      // |F| ≤ μF_z: rounding of the cubic in l_n, 1e-12 relative.
      EXPECT_LE(std::hypot(f.fx, f.fy), mu * fz * (1 + 1e-12)) << "κ " << k << " α " << a;
      EXPECT_GE(f.fx * k, 0.0);  // F_x = sign κ·F_ξ: traction forward, braking back
      EXPECT_LE(f.fy * a, 0.0);  // ISO: F_y = −sign α·F_η
      EXPECT_EQ(tire_force(TireModel::UA, p, fz, -a, k).fy, -f.fy);  // odd in α exactly
      // Beyond the critical slip (l_n ≤ 0) the whole patch slides: |F| = μF_z along (K_sS_s, K_αS_α).
      const double ex = p.ua_cslip * Ss, ey = p.ua_calpha * Sa;
      if (std::hypot(ex, ey) >= 3 * mu * fz) {
        EXPECT_NEAR(std::hypot(f.fx, f.fy), mu * fz, 1e-12 * fz);
        EXPECT_NEAR(std::abs(f.fx) * ey, std::abs(f.fy) * ex, 1e-9 * fz * std::hypot(ex, ey));  // parallel: rounding
      }
    }
  // Traction shortens the lateral slip: S_α = (1 − S_s)|tan α|. At κ = 1/99 (S_s = 0.01) and α = 0.01
  // (both in adhesion) the lateral force is that of S_α = 0.99 tan α with the adhesion length of the
  // combined slip: F_η = K_αS_α l² + μF_z sinθ(1 − 3l² + 2l³) evaluated by hand.
  const double k = 1.0 / 99, a = 0.01, Ss = 0.01, Sa = 0.99 * std::tan(a);
  const double mu = p.ua_umax - (p.ua_umax - p.ua_umin) * std::hypot(Ss, Sa);
  const double ex = p.ua_cslip * Ss, ey = p.ua_calpha * Sa, e = std::hypot(ex, ey), l = 1 - e / (3 * mu * fz);
  ASSERT_GT(l, 0.0);
  const double feta = ey * l * l + mu * fz * (ey / e) * (1 - 3 * l * l + 2 * l * l * l);
  EXPECT_NEAR(tire_force(TireModel::UA, p, fz, a, k).fy, -feta, 1e-12 * fz);
}

TEST(TireModels, UaIsContinuousAtTheCriticalSlipAngle) {
  const TireParams p = front();
  const double fz = kFzFront;
  // l = 0 where K_α tan α = 3μF_z with μ = U_max − (U_max − U_min) tan α: solve for tan α.
  const double tc = 3 * p.ua_umax * fz / (p.ua_calpha + 3 * fz * (p.ua_umax - p.ua_umin));
  const double ac = std::atan(tc), mu_c = p.ua_umax - (p.ua_umax - p.ua_umin) * tc, d = 1e-9;
  // Both sides → μ_c F_z; the slope there is at most (U_max − U_min)F_z ≈ 850 N/rad, times d.
  EXPECT_NEAR(tire_force(TireModel::UA, p, fz, ac - d).fy, -mu_c * fz, 1e-5);
  EXPECT_NEAR(tire_force(TireModel::UA, p, fz, ac + d).fy, -mu_c * fz, 1e-5);
}

TEST(TireModels, PureLateralLawsTakeALongitudinalStiffnessWhenGivenOne) {
  TireParams p = front();
  // No longitudinal stiffness: κ does nothing (the welded wheels' free rolling).
  for (TireModel m : {TireModel::Linear, TireModel::Bilinear, TireModel::Pacejka})
    EXPECT_EQ(tire_force(m, p, kFzFront, 0.02, 0.1).fx, 0.0) << to_string(m);
  p.long_stiffness = 156000;
  p.long_mu = 1.2;
  for (TireModel m : {TireModel::Linear, TireModel::Bilinear, TireModel::Pacejka}) {
    // Linear up to the cap, then μ_x F_z; F_y does not see κ. Products of decimals: 1e-9 N.
    EXPECT_NEAR(tire_force(m, p, kFzFront, 0.02, 0.01).fx, 1560.0, 1e-9) << to_string(m);
    EXPECT_NEAR(tire_force(m, p, kFzFront, 0.02, -0.2).fx, -1.2 * kFzFront, 1e-9) << to_string(m);
    EXPECT_EQ(tire_force(m, p, kFzFront, 0.02, 0.01).fy, tire_force(m, p, kFzFront, 0.02, 0.0).fy) << to_string(m);
  }
}

TEST(TireModels, NoLoadNoForce) {
  const TireParams p = front();
  for (TireModel m : kModels)
    for (double fz : {0.0, -100.0}) {
      EXPECT_EQ(cornering_stiffness(m, p, fz), 0.0) << to_string(m);
      for (double a : {-0.2, 0.0, 0.05, 0.5}) {
        const TireForce f = tire_force(m, p, fz, a, 0.1);
        EXPECT_EQ(f.fx, 0.0);
        EXPECT_EQ(f.fy, 0.0);
        EXPECT_EQ(f.mz, 0.0);
      }
    }
}

// ---------------------------------------------------------------------------------------------
// ISO 7401 metrics. Records sampled at h = 1 ms; the input is a linear ramp over 10 ms whose
// midpoint t50 falls between samples, and the response is the analytic step response started at t50.

constexpr double kH = 1e-3;

struct Record {
  std::vector<double> t, u, y;
};

template <class Step>
Record step_record(double t50, double duration, double u0, double du, double gain, Step step) {
  Record r;
  const double ramp = 0.01;
  for (int k = 0; k * kH <= duration + 1e-12; ++k) {
    const double t = k * kH, s = std::clamp((t - (t50 - ramp / 2)) / ramp, 0.0, 1.0);
    r.t.push_back(t);
    r.u.push_back(u0 + du * s);
    r.y.push_back(t >= t50 ? gain * step(t - t50) : 0.0);
  }
  return r;
}

double second_order(double t, double zeta, double wn) {
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  return 1 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
}

TEST(Iso7401, SecondOrderStepResponse) {
  const double zeta = 0.5, wn = 10, wd = wn * std::sqrt(1 - zeta * zeta), t50 = 0.2503;
  auto y = [&](double t) { return second_order(t, zeta, wn); };
  // 90 % time of the analytic response by bisection on [0, π/ω_d] (y rises monotonically there).
  double lo = 0, hi = std::numbers::pi / wd;
  for (int i = 0; i < 100; ++i) (y(0.5 * (lo + hi)) < 0.9 ? lo : hi) = 0.5 * (lo + hi);
  const double t90 = lo, overshoot = std::exp(-zeta * std::numbers::pi / std::sqrt(1 - zeta * zeta));
  for (double gain : {1.0, -1.0}) {
    const Record r = step_record(t50, 6.0, 0.0, 1.0, gain, y);
    const StepResponseMetrics m = step_response_metrics(r.t, r.u, r.y);
    // The ramp is linear between samples, so interpolation finds t50 to rounding.
    EXPECT_NEAR(m.t50, t50, 1e-12);
    // Envelope e^{−ζω t}/√(1−ζ²) ≈ 5e-11 at the window's start (4.75 s after the step).
    EXPECT_NEAR(m.steady_state, gain, 1e-9);
    EXPECT_TRUE(m.settled);
    EXPECT_TRUE(m.note.empty()) << m.note;
    // Linear interpolation of a 1 ms sample pair: time error ≤ h²|ÿ|/(8ẏ) ≈ 1e-6 s here.
    EXPECT_NEAR(m.response_time, t90, 1e-5);
    // Parabolic refinement of the sampled peak: vertex error ~h²|y⃛|/(6|ÿ|) ≈ 2e-6 s (the raw
    // sample alone would be within h/2 = 5e-4 s).
    EXPECT_NEAR(m.peak_time, std::numbers::pi / wd, 1e-5);
    // Peak value: the parabola's error is O(h³|y⃛|) ≈ 1.6e-7 at most (a raw sample could be off by
    // ½|ÿ|(h/2)² ≈ 2e-6, so this also checks the refinement).
    EXPECT_NEAR(m.peak_value, gain * (1 + overshoot), 2e-7);
    EXPECT_NEAR(m.overshoot, overshoot, 2e-7);
  }
}

TEST(Iso7401, FirstOrderStepResponse) {
  const double tau = 0.1, t50 = 0.4007;
  auto y = [&](double t) { return 1 - std::exp(-t / tau); };
  for (double gain : {2.5, -2.5}) {
    const Record r = step_record(t50, 5.0, 0.0, 1.0, gain, y);
    const StepResponseMetrics m = step_response_metrics(r.t, r.u, r.y);
    EXPECT_NEAR(m.t50, t50, 1e-12);  // exact interpolation of a linear ramp, rounding only
    // Tail e^{−3.6/τ} ≈ 2e-16 by the window's start: the mean is the gain up to the rounding of a
    // 1000-term trapezoidal sum (~1e-13).
    EXPECT_NEAR(m.steady_state, gain, 1e-11);
    EXPECT_TRUE(m.settled);
    // τ ln 10; linear interpolation error ≤ h²|ÿ|/(8ẏ) = h²/(8τ) ≈ 1.3e-6 s.
    EXPECT_NEAR(m.response_time, tau * std::log(10.0), 1e-5);
    // Monotone: the peak is the final value, equal to the steady state up to the e^{−46} tail and
    // the sum's rounding (as above).
    EXPECT_NEAR(m.overshoot, 0.0, 1e-11);
    EXPECT_NEAR(m.peak_value, gain, 1e-11);
  }
}

TEST(Iso7401, InputMayStartNonzeroAndStepDown) {
  // Same first-order response, input stepping from 0.3 to −0.7: only its change counts.
  const double tau = 0.1, t50 = 0.3004;
  const Record r = step_record(t50, 4.0, 0.3, -1.0, 1.0, [&](double t) { return 1 - std::exp(-t / tau); });
  const StepResponseMetrics m = step_response_metrics(r.t, r.u, r.y);
  EXPECT_NEAR(m.t50, t50, 1e-12);                             // rounding only, as above
  EXPECT_NEAR(m.response_time, tau * std::log(10.0), 1e-5);  // 1 ms interpolation, as above
}

TEST(Iso7401, UnsettledResponseSaysSo) {
  // A sustained 2 Hz oscillation of ±0.3 about 1: the 1 s window holds two periods, so its mean
  // is 1 to the trapezoidal rule's error (h²/12·|ÿ| ≈ 4e-6 relative); no steady state.
  const Record r = step_record(0.2, 5.0, 0.0, 1.0, 1.0, [](double t) { return 1 + 0.3 * std::sin(4 * std::numbers::pi * t); });
  const StepResponseMetrics m = step_response_metrics(r.t, r.u, r.y);
  EXPECT_FALSE(m.settled);
  EXPECT_NEAR(m.steady_state, 1.0, 1e-5);
  EXPECT_NE(m.note.find("not settled"), std::string::npos) << m.note;
  // A response still growing at the end of the record: not settled either.
  const Record g = step_record(0.2, 5.0, 0.0, 1.0, 1.0, [](double t) { return t; });
  EXPECT_FALSE(step_response_metrics(g.t, g.u, g.y).settled);
}

TEST(Iso7401, DegenerateRecordsGiveNaNWithAReason) {
  const Record zero = step_record(0.2, 3.0, 0.0, 1.0, 0.0, [](double) { return 1.0; });
  const StepResponseMetrics z = step_response_metrics(zero.t, zero.u, zero.y);
  EXPECT_EQ(z.steady_state, 0.0);
  EXPECT_FALSE(z.settled);
  EXPECT_TRUE(std::isnan(z.response_time) && std::isnan(z.overshoot) && std::isnan(z.peak_time));
  EXPECT_NE(z.note.find("zero steady state"), std::string::npos) << z.note;

  Record flat = step_record(0.2, 3.0, 0.0, 1.0, 1.0, [](double) { return 1.0; });
  std::fill(flat.u.begin(), flat.u.end(), 0.5);
  const StepResponseMetrics f = step_response_metrics(flat.t, flat.u, flat.y);
  EXPECT_TRUE(std::isnan(f.t50) && std::isnan(f.response_time));
  EXPECT_NE(f.note.find("no step"), std::string::npos) << f.note;

  const Record shortrec = step_record(0.2, 0.8, 0.0, 1.0, 1.0, [](double) { return 1.0; });
  const StepResponseMetrics s = step_response_metrics(shortrec.t, shortrec.u, shortrec.y);
  EXPECT_TRUE(std::isnan(s.steady_state) && std::isnan(s.response_time));
  EXPECT_FALSE(s.note.empty());

  // Two samples (a J-turn run with --set duration=0.01 at outputs.every 0.01) are a valid record,
  // too short to measure: the run reports NaN with the reason instead of failing.
  const StepResponseMetrics two = step_response_metrics({0, 0.01}, {0, 0}, {0, 0});
  EXPECT_TRUE(std::isnan(two.t50) && std::isnan(two.steady_state) && std::isnan(two.peak_value));
  EXPECT_EQ(two.note, "the record has 2 samples; the metrics need at least 3");
}

TEST(Iso7401, InvalidSeriesThrow) {
  const std::vector<double> t{0, 1, 2}, u{0, 1, 1}, y{0, 1, 1};
  EXPECT_THROW(step_response_metrics(t, u, {0, 1}), std::invalid_argument);
  EXPECT_THROW(step_response_metrics(t, {0, 1}, y), std::invalid_argument);
  EXPECT_THROW(step_response_metrics({0, 2, 1}, u, y), std::invalid_argument);
  EXPECT_NO_THROW(step_response_metrics(t, u, y, 0.5));
}

}  // namespace
}  // namespace loopsim
