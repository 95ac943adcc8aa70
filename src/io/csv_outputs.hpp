// Trajectory outputs as CSV (first column t, one header row, SI units): bodies.csv (URDF link
// frames in the world), joints.csv (coordinate and rate of every 1-DOF joint and loop), points.csv
// (world position and velocity of named link points). Rows are written whole, in batches: at most
// 0.1 s of wall time or 64 kB after they are made, and at close (one write per batch: the J-turn's
// outputs cost 11.2 ms with a write per row, 8.4 ms batched), so a run that fails leaves valid files
// with the rows up to the failure, and a killed one the rows up to its last 0.1 s. Every write and
// close is checked (OutputError naming the file); a value that is not finite is never written
// (OutputError naming the time and the column), and a batch that could only be written in part is
// cut back to its last whole row, so the file ends with a whole row. Header fields holding a
// comma, a quote or a newline are quoted as RFC 4180 says.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "model/scene.hpp"
#include "io/output_sink.hpp"

namespace loopsim {

class CsvFile {
 public:
  explicit CsvFile(const std::string& path);  // throws OutputError when it cannot be created
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  void header(const std::vector<std::string>& columns);  // written at once
  void row(const std::vector<double>& values);
  void flush();  // writes the rows made so far (checked)
  void close();  // flush() and close, checked; the destructor does both unchecked when close() was not called
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
  std::vector<std::string> columns_;
  long long size_ = 0;   // bytes of complete rows in the file: a failed write is cut back to here
  std::string pending_;  // whole rows not yet written
  std::chrono::steady_clock::time_point written_at_{};
  [[noreturn]] void failed(int error_number);
};

// A CSV field as RFC 4180 writes it: quoted when it holds a comma, a double quote or a line break,
// with each double quote doubled.
std::string csv_field(const std::string& text);
// The fields of one CSV line as RFC 4180 reads them (quoted fields may hold commas and "" quotes).
std::vector<std::string> csv_split(const std::string& line);


class BodiesCsv : public OutputSink {
 public:
  BodiesCsv(const Model& model, const OutputSettings& out, const std::string& path);
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;
  void flush() override { csv_.flush(); }
  void close() override { csv_.close(); }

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
  void flush() override { csv_.flush(); }
  void close() override { csv_.close(); }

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
  void flush() override { csv_.flush(); }
  void close() override { csv_.close(); }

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
