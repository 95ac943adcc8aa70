// Trajectory outputs as CSV (first column t, one header row, SI units): bodies.csv (URDF link
// frames in the world), joints.csv (coordinate and rate of every 1-DOF joint and loop), points.csv
// (world position and velocity of named link points). Each row is flushed as it is written, so a
// run that fails leaves valid files with the rows up to the failure.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "model/scene.hpp"
#include "sim/simulation.hpp"

namespace loopsim {

class CsvFile {
 public:
  explicit CsvFile(const std::string& path);  // throws std::runtime_error when it cannot be created
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  void header(const std::vector<std::string>& columns);
  void row(const std::vector<double>& values);

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
};

class BodiesCsv : public OutputSink {
 public:
  BodiesCsv(const Model& model, const OutputSettings& out, const std::string& path);
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;

 private:
  const Model& model_;
  std::vector<int> links_;
  CsvFile csv_;
  std::vector<double> row_;
};

class JointsCsv : public OutputSink {
 public:
  JointsCsv(const Model& model, const OutputSettings& out, const std::string& path);
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;

 private:
  const Model& model_;
  std::vector<int> joints_;
  std::vector<double> reference_;  // unwrapping of angles across ±π
  CsvFile csv_;
  std::vector<double> row_;
};

class PointsCsv : public OutputSink {
 public:
  PointsCsv(const Model& model, const OutputSettings& out, const std::string& path);
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;

 private:
  const Model& model_;
  struct Point {
    int body;
    Vec3 s;  // in the body frame (or world, for ground)
  };
  std::vector<Point> points_;
  CsvFile csv_;
  std::vector<double> row_;
};

}  // namespace loopsim
