// Vehicle channels (`outputs.channels`): the quantities a handling test reports, in the ISO 8855
// intermediate axes of the chassis (x_h: the chassis x axis projected on the road, unit; z: up;
// y_h = z × x_h, left), at the chassis COM:
//   roll_deg                 φ of the chassis frame's z-y-x (yaw, pitch, roll) angles, + right side down
//   yaw_rate_deg_s           ω·z (world), + for a left turn
//   lateral_acceleration_*   a·y_h, a the COM acceleration of Eq. 23 at the sample (g: / |gravity|)
//   sideslip_deg             atan2(V·y_h, V·x_h) of the COM velocity V
//   speed_m_s                |V| in the road plane
//   handwheel_deg, rack_m    the steering input and the driven rack coordinate
//   fz_<w>_n, slip_angle_<w>_deg, fy_<w>_n   per tyre fl, fr, rl, rr (tire_contact, ISO wheel axes;
//                            the slip angle is the kinematic one, F_y that of the relaxed slip)
//   fx_<w>_n, slip_ratio_<w>  per tyre, after the above: F_x (with rolling resistance and a welded
//                            wheel's drive) and κ (0 on a welded wheel)
// Each sample evaluates the accelerations once more, in its own Dynamics: the simulation's
// caches and counters are untouched. Rows go to channels.csv (written in batches, io/csv_outputs.hpp) and stay in
// memory for the end-of-run metrics and plots.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "dynamics/chassis.hpp"
#include "dynamics/driver_profile.hpp"
#include "dynamics/effects.hpp"
#include "io/csv_outputs.hpp"
#include "sim/simulation.hpp"

namespace loopsim {

class VehicleChannels : public OutputSink {
 public:
  // Throws InputError (at outputs in the scene) when the scene has no vehicle.chassis or the model
  // lacks tyres fl, fr, rl and rr, or the tires effect is not named.
  // An empty csv_path: no file (the channels are kept in memory and read with column()).
  VehicleChannels(Simulation& sim, const std::string& csv_path);
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;
  // In a run: the chassis acceleration from the run's interpolant, no Eq. 23 solve per sample.
  bool uses_accelerations() const override { return true; }
  void sample_with_accelerations(double t, const VecX& q, const VecX& v, const VecX& z, const VecX& vdot) override;
  void flush() override {
    if (csv_) csv_->flush();
  }
  void close() override {
    if (csv_) csv_->close();
  }

  static const std::vector<std::string>& columns();
  // One row at (t, q, v, z), in columns() order; the accelerations from Eq. 23 at that state
  // unless given.
  std::vector<double> evaluate(double t, const VecX& q, const VecX& v, const VecX& z, const VecX* vdot = nullptr);
  // A column of every sample so far.
  std::vector<double> column(const std::string& name) const;

 private:
  const Model& model_;
  const Scene& scene_;
  const Effects& effects_;
  ChassisRef chassis_;
  std::vector<int> tires_;           // fl, fr, rl, rr in Model::tires
  int rack_joint_ = -1;
  DriverProfile handwheel_;          // degrees
  Dynamics dynamics_;
  VecX vdot_, lambda_;
  std::unique_ptr<CsvFile> csv_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace loopsim
