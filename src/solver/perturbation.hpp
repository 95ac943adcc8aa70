// Deterministic pseudo-random perturbations of body coordinates (the same on every machine and
// every run: a 64-bit LCG, not <random>'s implementation-defined distributions).
#pragma once

#include <cstdint>

#include "model/state.hpp"

namespace loopsim {

class Perturbation {
 public:
  explicit Perturbation(std::uint64_t seed) : s_(seed) {}
  double uniform() {  // in [-1, 1)
    s_ = s_ * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s_ >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  }
  // Moves each body by up to `length` (m) and turns it by up to `angle` (rad) per axis.
  void apply(VecX& q, int nb, double length, double angle) {
    VecX dq(6 * nb);
    for (int b = 0; b < nb; ++b) {
      for (int k = 0; k < 3; ++k) dq(6 * b + k) = length * uniform();
      for (int k = 3; k < 6; ++k) dq(6 * b + k) = angle * uniform();
    }
    apply_increment(q, dq);
  }

 private:
  std::uint64_t s_;
};

}  // namespace loopsim
