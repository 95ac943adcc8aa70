#include "vehicle/tire_models.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace loopsim {

std::optional<TireModel> tire_model_from_string(std::string_view s) {
  if (s == "linear") return TireModel::Linear;
  if (s == "bilinear") return TireModel::Bilinear;
  if (s == "fiala") return TireModel::Fiala;
  if (s == "pacejka") return TireModel::Pacejka;
  if (s == "ua") return TireModel::UA;
  return std::nullopt;
}

std::string_view to_string(TireModel m) {
  switch (m) {
    case TireModel::Linear: return "linear";
    case TireModel::Bilinear: return "bilinear";
    case TireModel::Fiala: return "fiala";
    case TireModel::Pacejka: return "pacejka";
    case TireModel::UA: return "ua";
  }
  return "unknown";
}

double tmeasy_cornering_stiffness(const TireParams& p, double fz) {
  if (!(fz > 0.0) || !(p.nominal_load > 0.0)) return 0.0;
  const double q = fz / p.nominal_load;
  return std::max(0.0, q * (2.0 * p.c1 - 0.5 * p.c2 - (p.c1 - 0.5 * p.c2) * q));
}

namespace {

double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

// PAC2002 pure-lateral coefficients at load fz (> 0); valid = false where μ_y ≤ 0 or C ≤ 0.
struct Pac2002 {
  double B = 0, C = 0, D = 0, E = 0, Ky = 0;
  bool valid = false;
};

void require_pacejka(TireModel m, const TireParams& p) {
  if (m == TireModel::Pacejka && (!p.has_pacejka || !(p.fz0 > 0.0)))
    throw std::invalid_argument("tyre model 'pacejka' needs a PAC2002 parameter set (has_pacejka, fz0 > 0)");
}

Pac2002 pac2002(const TireParams& p, double fz) {
  Pac2002 c;
  const double dfz = (fz - p.fz0) / p.fz0;
  c.C = p.pcy1;
  c.D = (p.pdy1 + p.pdy2 * dfz) * fz;
  c.E = p.pey1 + p.pey2 * dfz;
  c.Ky = std::abs(p.pky1 * p.fz0 * std::sin(2.0 * std::atan(fz / (p.pky2 * p.fz0))));
  c.valid = c.C > 0.0 && c.D > 0.0;
  if (c.valid) c.B = c.Ky / (c.C * c.D);
  return c;
}

// Fiala friction at the combined slip √(κ² + tan²α).
double fiala_mu(const TireParams& p, double tan_alpha, double kappa) {
  const double s = std::min(1.0, std::hypot(kappa, tan_alpha));
  return p.umax - (p.umax - p.umin) * s;
}

// F_x of the pure-lateral laws on a spinning wheel: linear in κ up to the friction cap μ_x F_z.
double pure_longitudinal(const TireParams& p, double fz, double kappa) {
  if (!(p.long_stiffness > 0.0)) return 0.0;
  return sign(kappa) * std::min(p.long_stiffness * std::abs(kappa), std::max(0.0, p.long_mu * fz));
}

// UA combined-slip forces (header), signed.
TireForce ua_force(const TireParams& p, double fz, double alpha, double kappa) {
  TireForce f;
  const double Ss = kappa < 0.0 ? std::min(1.0, -kappa) : kappa / (1.0 + kappa);
  const double Sa = (kappa > 0.0 ? 1.0 - Ss : 1.0) * std::abs(std::tan(alpha));
  const double mu = p.ua_umax - (p.ua_umax - p.ua_umin) * std::min(1.0, std::hypot(Ss, Sa));
  if (!(mu > 0.0)) return f;
  const double muFz = mu * fz;
  const double fxi = p.ua_cslip * Ss, feta = p.ua_calpha * Sa;
  const double e = std::hypot(fxi, feta);
  if (!(e > 0.0)) return f;
  const double c = fxi / e, s = feta / e;
  const double ln = 1.0 - e / (3.0 * muFz);
  double Fxi, Feta;
  if (ln > 0.0) {
    const double slide = muFz * (1.0 - 3.0 * ln * ln + 2.0 * ln * ln * ln);
    Fxi = fxi * ln * ln + slide * c;
    Feta = feta * ln * ln + slide * s;
  } else {
    Fxi = muFz * c;
    Feta = muFz * s;
  }
  f.fx = sign(kappa) * Fxi;
  f.fy = -sign(alpha) * Feta;
  return f;
}

}  // namespace

double cornering_stiffness(TireModel m, const TireParams& p, double fz) {
  require_pacejka(m, p);
  if (!(fz > 0.0)) return 0.0;
  switch (m) {
    case TireModel::Linear: return tmeasy_cornering_stiffness(p, fz);
    case TireModel::Bilinear: return p.mu > 0.0 ? tmeasy_cornering_stiffness(p, fz) : 0.0;
    case TireModel::Fiala: return p.umax > 0.0 ? tmeasy_cornering_stiffness(p, fz) : 0.0;
    case TireModel::Pacejka: {
      const Pac2002 c = pac2002(p, fz);
      return c.valid ? c.Ky : 0.0;
    }
    case TireModel::UA: return p.ua_umax > 0.0 ? std::max(0.0, p.ua_calpha) : 0.0;
  }
  return 0.0;
}

TireForce tire_force(TireModel m, const TireParams& p, double fz, double alpha, double kappa) {
  TireForce f;
  require_pacejka(m, p);
  if (!(fz > 0.0)) return f;
  const double s = sign(alpha), a = std::abs(alpha);
  switch (m) {
    case TireModel::Linear: {
      f.fy = -s * tmeasy_cornering_stiffness(p, fz) * a;
      break;
    }
    case TireModel::Bilinear: {
      const double Ca = tmeasy_cornering_stiffness(p, fz);
      const double lin = (p.alpha1 > 0.0 && a > p.alpha1) ? Ca * p.alpha1 + p.slope2 * (a - p.alpha1) : Ca * a;
      f.fy = -s * std::clamp(lin, 0.0, std::max(0.0, p.mu * fz));
      break;
    }
    case TireModel::Fiala: {
      const double Ca = tmeasy_cornering_stiffness(p, fz);
      const double ta = std::tan(a);
      const double mu = fiala_mu(p, ta, kappa);
      if (!(mu > 0.0)) break;  // no friction left: no force
      const double muFz = mu * fz;
      // Longitudinal: linear up to κ_crit = μF_z/(2C_s), then the sliding branch (continuous there).
      if (p.cslip > 0.0) {
        const double ak = std::abs(kappa);
        f.fx = ak < muFz / (2.0 * p.cslip) ? p.cslip * kappa
                                            : sign(kappa) * (muFz - muFz * muFz / (4.0 * ak * p.cslip));
      }
      // Lateral: x = 1 − H = C_α|tan α|/(3μF_z); x ≥ 1 is |α| ≥ α_crit (full sliding).
      const double x = Ca * ta / (3.0 * muFz);
      if (x < 1.0) {
        const double H = 1.0 - x;
        f.fy = -s * muFz * x * (3.0 - 3.0 * x + x * x);
        f.mz = s * muFz * p.width * x * H * H * H;
      } else {
        f.fy = -s * muFz;
      }
      break;
    }
    case TireModel::Pacejka: {
      const Pac2002 c = pac2002(p, fz);
      if (!c.valid) break;
      const double Ba = c.B * a;
      f.fy = -s * c.D * std::sin(c.C * std::atan(Ba - c.E * (Ba - std::atan(Ba))));
      break;
    }
    case TireModel::UA: return ua_force(p, fz, alpha, kappa);
  }
  if (m != TireModel::Fiala) f.fx = pure_longitudinal(p, fz, kappa);
  return f;
}

}  // namespace loopsim
