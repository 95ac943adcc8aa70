// OutputSink: what a run hands its outputs (CSV files, vehicle channels, frames) at their own
// clocks. It lives in io/ so that the writers need nothing of the simulation that drives them
// (io/ is below sim/: sim/simulation.hpp includes this, never the other way).
#pragma once

#include "common/math.hpp"

namespace loopsim {

// Receives the state at its own output times t = 0, P, 2P, ... (and the final time when P does not
// divide the duration), interpolated between integration steps: P = period(), or the scene's
// outputs.every when period() is 0. Frames have their own clock (render.fps), CSVs theirs.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual double period() const { return 0.0; }
  // z: the effects' auxiliary states (Effects::aux_size(), often empty).
  virtual void sample(double t, const VecX& q, const VecX& v, const VecX& z) = 0;
  // A sink that needs the accelerations v̇ at its samples says so; the run then calls
  // sample_with_accelerations with v̇ of the same interpolant the sample's state comes from (the
  // derivative of the step's cubic Hermite, O(h³)), instead of the sink solving Eq. 23 again at
  // every sample.
  virtual bool uses_accelerations() const { return false; }
  virtual void sample_with_accelerations(double t, const VecX& q, const VecX& v, const VecX& z, const VecX& /*vdot*/) {
    sample(t, q, v, z);
  }
  // Writes out what the sink holds so far (a file sink batches its rows), checked (OutputError);
  // run() calls it before it returns, so its files are whole to the time reached.
  virtual void flush() {}
  // Closes what the sink writes, checked (OutputError); sample() throws OutputError too.
  virtual void close() {}
};

}  // namespace loopsim
