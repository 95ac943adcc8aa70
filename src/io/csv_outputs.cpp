#include "io/csv_outputs.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <sstream>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"

namespace loopsim {

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        out.back() += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

CsvFile::CsvFile(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) failed(errno);
}

CsvFile::~CsvFile() {
  if (fd_ < 0) return;
  try {
    flush();  // the rows made so far, best effort (an error here has nowhere to go)
  } catch (...) {
  }
  if (fd_ >= 0) ::close(fd_);
}

void CsvFile::failed(int error_number) {
  if (fd_ >= 0) {
    // Whatever part of a row reached the file goes again: the file ends with a whole row.
    // (Best effort: a truncation that fails leaves the part, and the error below is still raised.)
    [[maybe_unused]] const int cut = ::ftruncate(fd_, size_);
    ::close(fd_);
    fd_ = -1;
  }
  throw OutputError("cannot write " + path_ + ": " + std::strerror(error_number ? error_number : EIO));
}

void CsvFile::flush() {
  written_at_ = std::chrono::steady_clock::now();
  if (pending_.empty()) return;
  if (fd_ < 0) throw OutputError("cannot write " + path_ + ": the file was closed after an earlier failure");
  size_t done = 0;
  while (done < pending_.size()) {
    const ssize_t n = ::write(fd_, pending_.data() + done, pending_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      // Keep the whole rows that reached the file; failed() cuts the rest of the batch.
      const int error_number = n < 0 ? errno : ENOSPC;
      const size_t whole = done == 0 ? 0 : pending_.rfind('\n', done - 1) + 1;  // npos + 1 = 0
      size_ += static_cast<long long>(whole);
      pending_.clear();
      failed(error_number);
    }
    done += static_cast<size_t>(n);
  }
  size_ += static_cast<long long>(pending_.size());
  pending_.clear();
}

void CsvFile::close() {
  if (fd_ < 0) return;
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw OutputError("cannot write " + path_ + ": " + std::strerror(errno));
}

void CsvFile::header(const std::vector<std::string>& columns) {
  columns_ = columns;
  for (size_t i = 0; i < columns.size(); ++i) {
    if (i) pending_ += ',';
    pending_ += csv_field(columns[i]);
  }
  pending_ += '\n';
  flush();
}

void CsvFile::row(const std::vector<double>& values) {
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i])) {
      std::ostringstream m;
      m.precision(6);
      m << "t = " << values[0] << " s: " << (i < columns_.size() ? columns_[i] : "column " + std::to_string(i)) << " is not finite ("
        << values[i] << "); it was not written to " << path_;
      throw OutputError(m.str());
    }
  // The shortest digits that read back as the same double (std::to_chars: round-trip exact, and
  // about 5× faster than printf's %.16g, which was 12 % of a J-turn run with its outputs).
  // Appended to the batch (header): a write per 0.1 s or 64 kB, not per row.
  const size_t start = pending_.size();
  pending_.resize(start + values.size() * 25 + 1);
  char* at = pending_.data() + start;
  char* const end = pending_.data() + pending_.size();
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) *at++ = ',';
    at = std::to_chars(at, end, values[i]).ptr;  // ≤ 24 characters for any finite double
  }
  *at++ = '\n';
  pending_.resize(static_cast<size_t>(at - pending_.data()));
  if (pending_.size() >= (std::size_t(1) << 16) || std::chrono::steady_clock::now() - written_at_ >= std::chrono::milliseconds(100))
    flush();
}

BodiesCsv::BodiesCsv(const Model& model, const OutputSettings& out, const std::string& path) : model_(model), csv_(path) {
  if (out.all_bodies)
    for (size_t l = 0; l < model.links.size(); ++l) links_.push_back(static_cast<int>(l));
  else
    for (const auto& name : out.bodies) links_.push_back(model.find_link(name));
  std::vector<std::string> cols{"t"};
  for (int l : links_)
    for (const char* c : {".x", ".y", ".z", ".qw", ".qx", ".qy", ".qz"}) cols.push_back(model.links[l].name + c);
  csv_.header(cols);
}

void BodiesCsv::sample(double t, const VecX& q, const VecX&, const VecX&) {
  row_.assign(1, t);
  for (int l : links_) {
    const Link& link = model_.links[l];
    const Transform X = link.body == kGround ? link.X_BL : body_pose(q, link.body) * link.X_BL;
    Quat p(X.R);
    if (p.w() < 0) p.coeffs() *= -1.0;  // one sign convention: qw ≥ 0
    row_.insert(row_.end(), {X.p.x(), X.p.y(), X.p.z(), p.w(), p.x(), p.y(), p.z()});
  }
  csv_.row(row_);
}

JointsCsv::JointsCsv(const Model& model, const OutputSettings& out, const std::string& path) : model_(model), csv_(path) {
  if (out.all_joints) {
    for (size_t j = 0; j < model.joints.size(); ++j)
      if (has_scalar_coordinate(model.joints[j].type)) joints_.push_back(static_cast<int>(j));
  } else {
    for (const auto& name : out.joints) joints_.push_back(model.find_joint(name));
  }
  reference_.assign(joints_.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<std::string> cols{"t"};
  for (int j : joints_) {
    cols.push_back(model.joints[j].name + ".q");
    cols.push_back(model.joints[j].name + ".qd");
  }
  csv_.header(cols);
}

void JointsCsv::sample(double t, const VecX& q, const VecX& v, const VecX&) {
  row_.assign(1, t);
  for (size_t k = 0; k < joints_.size(); ++k) {
    const CoordinateRates r = joint_coordinate_rates(model_, joints_[k], q, v, reference_[k]);
    if (model_.joints[joints_[k]].type != JointType::Prismatic) reference_[k] = r.value;
    row_.push_back(r.value);
    row_.push_back(r.rate);
  }
  csv_.row(row_);
}

PointsCsv::PointsCsv(const Model& model, const OutputSettings& out, const std::string& path) : model_(model), csv_(path) {
  std::vector<std::string> cols{"t"};
  for (const auto& p : out.points) {
    const Link& link = model.links[model.find_link(p.link)];
    points_.push_back({link.body, link.X_BL * p.xyz});
    for (const char* c : {".x", ".y", ".z", ".vx", ".vy", ".vz"}) cols.push_back(p.name + c);
  }
  csv_.header(cols);
}

void PointsCsv::sample(double t, const VecX& q, const VecX& v, const VecX&) {
  row_.assign(1, t);
  for (const Point& p : points_) {
    Vec3 x = p.s, xd = Vec3::Zero();
    if (p.body != kGround) {
      const Transform X = body_pose(q, p.body);
      x = X * p.s;
      xd = v.segment<3>(6 * p.body) + X.R * v.segment<3>(6 * p.body + 3).cross(p.s);
    }
    row_.insert(row_.end(), {x.x(), x.y(), x.z(), xd.x(), xd.y(), xd.z()});
  }
  csv_.row(row_);
}

}  // namespace loopsim
