// The numerical thresholds of the solver, each derived from double precision rather than tuned
// (DESIGN.md §9: "tolerances follow from what the algorithm promises; one header names them").
//
//  * kUnitRoundoff u = 2⁻⁵³: the relative rounding error of one floating-point operation.
//  * gamma(n) = n·u / (1 − n·u): the classic bound on the relative error of a sum or dot product of
//    n terms (Higham, "Accuracy and Stability of Numerical Algorithms", §3.1): |fl(Σ xᵢyᵢ) − Σ xᵢyᵢ|
//    ≤ γₙ Σ |xᵢ||yᵢ|. Every "rounding floor" below is such a bound, evaluated for the actual terms.
//  * kReleaseThreshold = √u. A constraint direction (a mode of the row-scaled Φ_q M⁻¹ Φ_qᵀ) whose
//    eigenvalue σ is below √u is treated as numerically dependent in the acceleration solve (Eq. 23)
//    and the velocity projection (Eq. 21): near a singular pose the multiplier of that direction is
//    a ratio g/σ of two vanishing quantities, computed with an absolute error of order u·|g| in g, so
//    its relative error u/σ exceeds √u exactly when σ < √u — fewer than half the digits are right.
//    Those directions are released (regularized), not enforced; the position projection (Eq. 17)
//    always enforces every row (kExactThreshold).
//  * kExactThreshold(n) = γₙ: a pivot below the rounding error of the row's own diagonal
//    (a sum of n products) is indistinguishable from zero; the regularization there is only a guard
//    that keeps the factorization finite at an exactly singular instant.
#pragma once

#include <cmath>
#include <limits>

namespace loopsim::numerics {

inline constexpr double kUnitRoundoff = std::numeric_limits<double>::epsilon() / 2;

inline constexpr double gamma(int n) { return n * kUnitRoundoff / (1.0 - n * kUnitRoundoff); }

inline const double kReleaseThreshold = std::sqrt(kUnitRoundoff);

}  // namespace loopsim::numerics
