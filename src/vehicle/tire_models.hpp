// Tyre force laws (vehicle-data §8): pure functions of the vertical load F_z, the slip angle α and
// the longitudinal slip κ. No model, no state, no relaxation: the tyre effect computes the slips
// at the contact point (and holds UA's relaxed slip angle as a state, tires.hpp) and calls these.
//
// Signs are ISO 8855 (vehicle-data §8, "Slip quantities"): α = atan(V_sy/|V_x|), and a positive
// slip angle gives a negative lateral force, F_y = −C_α α for small α. Every law is odd in α
// (F_y(−α) = −F_y(α), computed from |α| and then signed, so the symmetry is exact), and
// F_y·α ≤ 0. F_z ≤ 0 (wheel off the ground) gives zero force. α is an angle in (−π/2, π/2).
//
// Load-dependent cornering stiffness, TMeasy's quadratic rule (Chrono ChTMeasyTire::InterpQ, §8.1)
//   C_α(F_z) = q·(2c₁ − c₂/2 − (c₁ − c₂/2)·q),   q = F_z/p_n,
// the parabola through C_α(0) = 0, C_α(p_n) = c₁ and C_α(2p_n) = c₂, clipped at 0 beyond its
// second zero (q = (2c₁ − c₂/2)/(c₁ − c₂/2), far above any wheel load). Linear, bilinear and Fiala
// use it; a load-proportional stiffness is c₂ = 2c₁.
//
// Linear:    F_y = −C_α α.
// Bilinear:  F_y = −sign α · min(f(|α|), μF_z),  f = C_α|α| for |α| ≤ α₁ (or when α₁ = 0),
//            f = C_α α₁ + C₂(|α| − α₁) beyond α₁ (C₂ = slope2; clipped at 0 if C₂ < 0).
// Fiala (brush; Chrono ChFialaTire::FialaPatchForces, §8.2):
//   μ = U_max − (U_max − U_min)·min(1, √(κ² + tan²α))        (friction falls with combined slip)
//   α_crit = atan(3μF_z/C_α)
//   |α| ≤ α_crit:  H = 1 − C_α|tan α|/(3μF_z),
//                  F_y = −μF_z(1 − H³)·sign α,   M_z = μF_z·w·(1 − H)H³·sign α
//   |α| > α_crit:  F_y = −μF_z·sign α,           M_z = 0
//   F_x = C_s κ for |κ| < μF_z/(2C_s), else sign κ·(μF_z − (μF_z)²/(4|κ|C_s))
//   (w = width, C_s = cslip). With x = 1 − H the code evaluates 1 − H³ = x(3 − 3x + x²), which
//   keeps full precision as α → 0. μ is taken at the current slip, so α_crit moves with α; the
//   branch test |α| ≤ α_crit is the same as H ≥ 0, and F_y = −μF_z at H = 0 from both sides:
//   the force is continuous at α_crit. dF_y/dα at α = 0 is −C_α (the μ(α) term enters at O(α²)).
// Pacejka (PAC2002 pure lateral, zero camber, no shifts S_H = S_V = 0; §8.5):
//   dfz = (F_z − F_z0′)/F_z0′,   C = PCY1,   μ_y = PDY1 + PDY2·dfz,   D = μ_y F_z,
//   K_y = |PKY1·F_z0′·sin(2 atan(F_z/(PKY2·F_z0′)))|,   B = K_y/(C D),   E = PEY1 + PEY2·dfz,
//   F_y = −sign α · D sin(C atan(B|α| − E(B|α| − atan B|α|))).
//   The .tir files write PKY1 < 0 (TYDEX: F_y = K_y α with the ISO α); here K_y is its magnitude
//   and the sign is the ISO one above, whatever the sign of PKY1. |F_y| ≤ D. Where μ_y ≤ 0 (a
//   load far above F_z0′, F_z0′(1 − PDY1/PDY2) ≈ 26.8 kN for the Sedan set) the force is zero.
//
// UA (University of Arizona, Gim & Nikravesh; ADAMS/Tire's UA; §8.3), combined κ and α, zero
// camber (S_γ = 0: the laws take no camber), constant stiffnesses K_s = cslip, K_α = calpha:
//   S_s = |κ| in braking (κ < 0), κ/(1 + κ) in traction (κ > 0)   (RecurDyn's s with ISO κ)
//   S_α = |tan α| in braking, (1 − S_s)|tan α| in traction
//   μ = U_max − (U_max − U_min)·min(1, √(S_s² + S_α²))
//   l_n = 1 − √((K_s S_s)² + (K_α S_α)²)/(3μF_z)          (normalised adhesion length)
//   l_n > 0:  F_ξ = K_s S_s l_n² + μF_z cosθ (1 − 3l_n² + 2l_n³),  F_η likewise with K_α S_α, sinθ
//             (cosθ, sinθ = K_s S_s, K_α S_α over their hypot)
//   l_n ≤ 0:  (F_ξ, F_η) = μF_z (cosθ, sinθ)                 (the whole patch slides)
//   F_x = sign κ·F_ξ,  F_y = −sign α·F_η,  M_z = 0.
//   For κ = 0 this is Fiala's F_y exactly (K_αS_α l_n² + μF_z(1 − 3l_n² + 2l_n³) = μF_z(1 − l_n³));
//   dF_y/dα = −K_α and dF_x/dκ = K_s at zero slip; |F| ≤ μF_z. The first-order lateral relaxation
//   (σ dα′/dt + |V_x| α′ = |V_x| α, σ = relaxation length) is a state of the tyre effect
//   (tires.hpp); this function takes the slip angle it is given.
//
// Longitudinal force of the pure-lateral laws (linear, bilinear, Pacejka) when the wheel spins
// (κ ≠ 0 only then): F_x = sign κ·min(C_x|κ|, μ_x F_z) with C_x = long_stiffness, μ_x = long_mu
// (no combined-slip coupling: F_y does not see κ). long_stiffness = 0: F_x = 0.
// Fiala and UA have M_z and F_x as above; the other laws have M_z = 0.
#pragma once

#include <optional>
#include <string_view>

namespace loopsim {

enum class TireModel { Linear, Bilinear, Fiala, Pacejka, UA };

// "linear", "bilinear", "fiala", "pacejka", "ua" (exact spelling); nullopt for anything else.
std::optional<TireModel> tire_model_from_string(std::string_view s);
std::string_view to_string(TireModel m);

struct TireParams {
  // C_α(F_z) by the quadratic rule above: c1 at p_n, c2 at 2p_n (N/rad); p_n = nominal_load (N).
  double nominal_load = 0, c1 = 0, c2 = 0;
  double mu = 1.0;                 // bilinear: |F_y| ≤ μ F_z
  double alpha1 = 0, slope2 = 0;   // bilinear second slope C₂ (N/rad) beyond α₁ (rad); α₁ = 0: none
  double umax = 1.0, umin = 0.8;   // Fiala friction at zero / full combined slip
  double cslip = 0;                // Fiala longitudinal slip stiffness C_s (N); 0: no F_x
  double width = 0;                // Fiala tread width w for M_z (m); 0: no M_z
  // PAC2002 pure lateral; fz0 = F_z0′ = FNOMIN·LFZO (N). Pacejka throws without has_pacejka.
  bool has_pacejka = false;
  double fz0 = 0, pcy1 = 0, pdy1 = 0, pdy2 = 0, pey1 = 0, pey2 = 0, pky1 = 0, pky2 = 0;
  // UA: K_α (N/rad), K_s (N), friction at zero / full slip; relaxation length σ (m, 0: none).
  double ua_calpha = 0, ua_cslip = 0, ua_umax = 1.0, ua_umin = 0.8, ua_relaxation = 0;
  // Longitudinal force of linear, bilinear and Pacejka on a spinning wheel.
  double long_stiffness = 0, long_mu = 1.0;
};

// C_α(F_z) of the quadratic rule (N/rad), ≥ 0; 0 for F_z ≤ 0 or p_n ≤ 0.
double tmeasy_cornering_stiffness(const TireParams& p, double fz);

// |dF_y/dα| at α = 0 (N/rad), ≥ 0: C_α(F_z) for linear, bilinear (0 if μ ≤ 0) and Fiala (0 if
// U_max ≤ 0); K_y for Pacejka (0 where μ_y ≤ 0); K_α for UA (0 if U_max ≤ 0). 0 for F_z ≤ 0. Throws as tire_force does.
double cornering_stiffness(TireModel m, const TireParams& p, double fz);

struct TireForce {
  double fx = 0, fy = 0, mz = 0;  // N, N, N m, in the ISO wheel axes
};

// Forces at load fz (N), slip angle alpha (rad) and longitudinal slip kappa (0 for free rolling).
// Throws std::invalid_argument for Pacejka without a parameter set (has_pacejka false, fz0 ≤ 0).
TireForce tire_force(TireModel m, const TireParams& p, double fz, double alpha, double kappa = 0.0);

}  // namespace loopsim
