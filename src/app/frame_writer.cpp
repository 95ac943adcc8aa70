// FrameWriter, FrameSink and write_video (frame_writer.hpp): the GL drawing, the PNG encoder thread,
// frames/index.csv and ffmpeg.
#include "app/frame_writer.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "render/mesh_cache.hpp"
#include "render/overlay.hpp"
#include "io/files.hpp"
#include "render/png_io.hpp"

extern char** environ;

namespace loopsim {

namespace fs = std::filesystem;

FrameWriter::FrameWriter(const Model& model, const render::FrameSettings& settings, const fs::path& dir)
    : model_(model), settings_(settings), frames_dir_(dir / "frames") {
  if (settings_.mode == render::FrameSettings::CameraMode::Follow) {
    follow_link_ = model.find_link(settings_.follow_link);
    if (follow_link_ < 0)
      throw InputError({model.file, 0}, "render.camera.link names unknown link '" + settings_.follow_link + "'");
  }
  // Every mesh read before the first frame (and before the run): a file assimp cannot read is bad
  // input at the link that names it, not a failure in the middle of the frames.
  for (const Link& link : model.links)
    for (const VisualSpec& visual : link.visuals) {
      if (visual.geometry.kind != GeometrySpec::Kind::Mesh || visual.geometry.mesh_path.empty()) continue;
      try {
        render::MeshCache::shared().get(visual.geometry.mesh_path);
      } catch (const std::exception& e) {
        throw InputError(link.where, "link '" + link.name + "': its visual mesh (" + visual.geometry.mesh_uri +
                                         ") cannot be read: " + SourceLocation::one_line(e.what()));
      }
    }
  fs::create_directories(frames_dir_);
  for (const auto& e : fs::directory_iterator(frames_dir_))
    if (e.path().filename().string().rfind("frame_", 0) == 0 || e.path().filename().string().rfind("index.csv.tmp", 0) == 0)
      fs::remove(e.path());
  renderer_ = std::make_unique<render::Renderer>(settings_.options);
  write_index();
  encoder_ = std::thread([this] { encode_loop(); });
}

FrameWriter::~FrameWriter() {
  try {
    finish();
  } catch (...) {
  }
}

void FrameWriter::encode_loop() {
  for (;;) {
    std::pair<std::string, render::Image> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return !queue_.empty() || done_; });
      if (queue_.empty()) return;
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    cv_.notify_all();
    try {
      const std::string tmp = job.first + ".tmp";
      render::write_png(tmp, job.second, settings_.compression);
      if (std::rename(tmp.c_str(), job.first.c_str()) != 0)
        throw OutputError("cannot write " + job.first + ": " + std::strerror(errno));
      std::lock_guard<std::mutex> lock(mutex_);
      ++written_;
      if (std::chrono::steady_clock::now() - index_time_ > std::chrono::milliseconds(200)) write_index();
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (error_.empty()) error_ = e.what();
      std::remove((job.first + ".tmp").c_str());
    }
  }
}

void FrameWriter::write_index() {
  if (written_ == indexed_ && written_ > 0) return;
  std::string text = "frame,time\n";
  char row[64];
  for (long k = 0; k < written_; ++k) {
    std::snprintf(row, sizeof row, "%ld,%.17g\n", k, times_[k]);
    text += row;
  }
  write_file_atomic((frames_dir_ / "index.csv").string(), text, false);
  indexed_ = written_;
  index_time_ = std::chrono::steady_clock::now();
}

void FrameWriter::frame(double t, const std::vector<Transform>& X_WL, double channel) {
  render::Image image = render::draw_frame(*renderer_, model_, settings_, X_WL, t, channel);
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06ld.png", count_);
  {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return queue_.size() < 4; });  // bounded: at most four frames in memory
    if (!error_.empty()) throw OutputError(error_);
    times_.push_back(t);
    queue_.emplace_back((frames_dir_ / name).string(), std::move(image));
  }
  cv_.notify_all();
  ++count_;
}

void FrameWriter::finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (done_) return;
    done_ = true;
  }
  cv_.notify_all();
  if (encoder_.joinable()) encoder_.join();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      indexed_ = -1;  // written once more, whatever the throttle says
      write_index();
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    }
  }
  if (!error_.empty()) throw OutputError(error_);
}

FrameSink::FrameSink(const Model& model, FrameWriter& writer, double fps, const std::string& channel)
    : model_(model), writer_(writer), fps_(fps), reference_(std::numeric_limits<double>::quiet_NaN()) {
  if (channel.empty()) return;
  const auto dot = channel.rfind('.');
  const std::string joint = channel.substr(0, dot), what = dot == std::string::npos ? "" : channel.substr(dot + 1);
  channel_joint_ = model.find_joint(joint);
  if (channel_joint_ < 0 || (what != "q" && what != "qd") || !has_scalar_coordinate(model.joints[channel_joint_].type))
    throw InputError({model.file, 0}, "render.overlay.channel must be <joint>.q or <joint>.qd of a 1-DOF joint, not '" + channel + "'");
  channel_rate_ = what == "qd";
}

void FrameSink::sample(double t, const VecX& q, const VecX& v, const VecX&) {
  double channel = std::numeric_limits<double>::quiet_NaN();
  if (channel_joint_ >= 0) {
    const CoordinateRates r = joint_coordinate_rates(model_, channel_joint_, q, v, reference_);
    if (model_.joints[channel_joint_].type != JointType::Prismatic) reference_ = r.value;
    channel = channel_rate_ ? r.rate : r.value;
  }
  writer_.frame(t, link_poses(model_, q), channel);
}

std::string write_video(const fs::path& dir, double fps) {
  // posix_spawnp with an argument vector: no shell sees the paths, whatever characters they hold.
  const std::vector<std::string> args = {"ffmpeg", "-loglevel", "error", "-y", "-framerate", std::to_string(fps),
                                         "-i", (dir / "frames" / "frame_%06d.png").string(), "-pix_fmt", "yuv420p",
                                         "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", (dir / "video.mp4").string()};
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int e = ::posix_spawnp(&pid, "ffmpeg", nullptr, nullptr, argv.data(), environ);
  if (e == ENOENT) return "video skipped: ffmpeg is not on the PATH";
  if (e != 0) return std::string("video failed: ffmpeg could not be started: ") + std::strerror(e);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return std::string("video failed: ") + std::strerror(errno);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? "video: " + (dir / "video.mp4").string()
                                                       : "video failed: ffmpeg returned an error";
}

}  // namespace loopsim
