// FrameWriter, FrameSink and write_video (frame_writer.hpp): the GL drawing, the PNG encoder thread,
// frames/index.csv and ffmpeg.
#include "app/frame_writer.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "dynamics/constraints.hpp"
#include "dynamics/kinematics.hpp"
#include "render/mesh_cache.hpp"
#include "render/overlay.hpp"
#include "io/files.hpp"
#include "render/png_io.hpp"

extern char** environ;

namespace loopsim {

namespace fs = std::filesystem;

FrameWriter::FrameWriter(const Model& model, const render::FrameSettings& settings, const fs::path& dir, int draw_threads)
    : model_(model), settings_(settings), frames_dir_(dir / "frames") {
  if (settings_.mode == render::FrameSettings::CameraMode::Follow && model.find_link(settings_.follow_link) < 0)
    throw InputError({model.file, 0}, "render.camera.link names unknown link '" + settings_.follow_link + "'");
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
  // Two drawing threads pay where drawing bounds the frame rate, on frames of up to a megapixel
  // (J-turn, against one thread: 0.79–0.88× the wall time at 640×480, 0.80–0.83× at 960×540,
  // 0.92× at 1280×720). On larger frames the one PNG encoder bounds it and a second context only
  // adds its memory: 1.0× at 1920×1080 and 2560×1440; at 8192² 1.17× and 2.9 against 1.6 GB.
  const long pixels = long(settings_.options.width) * settings_.options.height;
  if (draw_threads <= 0) draw_threads = std::thread::hardware_concurrency() >= 2 && pixels <= (1L << 20) ? 2 : 1;
  // Each drawing thread makes its renderer (its GL context is current on that thread only); the
  // constructor waits for them, so that a context that cannot be made is an error here.
  std::exception_ptr failed;
  try {
    for (int k = 0; k < draw_threads; ++k) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++drawing_;
      }
      try {
        drawers_.emplace_back([this, k] { draw_loop(k); });
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        --drawing_;
        throw;
      }
    }
    encoder_ = std::thread([this] { encode_loop(); });
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return ready_ == draw_threads; });
    failed = error_;
    if (!failed) write_index();
  } catch (...) {  // a thread that cannot be started, index.csv that cannot be written
    failed = std::current_exception();
  }
  if (failed) {  // no thread is left running: an exception leaving here with one would terminate
    try {
      finish();
    } catch (...) {
    }
    std::rethrow_exception(failed);
  }
}

FrameWriter::~FrameWriter() {
  try {
    finish();
  } catch (...) {
  }
}

std::string FrameWriter::frame_path(long index) const {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06ld.png", index);
  return (frames_dir_ / name).string();
}

void FrameWriter::fail(std::exception_ptr e, long index) {
  if (index < stop_at_) {
    stop_at_ = index;
    error_ = e;
  }
  const auto after = [&](const auto& x) { return x.index >= stop_at_; };
  jobs_.erase(std::remove_if(jobs_.begin(), jobs_.end(), after), jobs_.end());
  encoded_.erase(std::remove_if(encoded_.begin(), encoded_.end(), after), encoded_.end());
  cv_.notify_all();
}

void FrameWriter::draw_loop(int k) {
  std::unique_ptr<render::Renderer> renderer;
  std::exception_ptr made;
  try {
    render::RenderOptions options = settings_.options;
    options.gl_instance = k;  // a copy of Mesa of its own: its own rasterizer threads
    renderer = std::make_unique<render::Renderer>(options);
  } catch (...) {
    made = std::current_exception();
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (made) fail(made, -1);
  ++ready_;
  cv_.notify_all();
  render::FrameSettings settings = settings_;
  while (renderer) {
    cv_.wait(lock, [&] { return !jobs_.empty() || finished_; });
    if (jobs_.empty()) break;
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    settings.camera = job.camera;
    settings.camera_placed = job.camera_placed;
    cv_.notify_all();
    lock.unlock();
    render::Image image;
    std::exception_ptr drawn;
    try {
      image = render::draw_frame(*renderer, model_, settings, job.X_WL, job.t, job.channel);
    } catch (...) {
      drawn = std::current_exception();
    }
    lock.lock();
    if (drawn) {
      fail(drawn, job.index);
      continue;
    }
    cv_.wait(lock, [&] { return encoded_.size() < 4; });  // at most four images waiting to be encoded
    if (job.index < stop_at_) encoded_.push_back({job.index, std::move(image)});
    cv_.notify_all();
  }
  --drawing_;
  cv_.notify_all();
  lock.unlock();
  renderer.reset();  // its context is current on this thread
}

void FrameWriter::encode_loop() {
  for (;;) {
    Encoded job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return !encoded_.empty() || (drawing_ == 0 && finished_); });
      if (encoded_.empty()) return;
      job = std::move(encoded_.front());
      encoded_.pop_front();
    }
    cv_.notify_all();
    const std::string path = frame_path(job.index), tmp = path + ".tmp";
    try {
      render::write_png(tmp, std::move(job.image), settings_.compression);
      if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw OutputError("cannot write " + path + ": " + std::strerror(errno));
    } catch (...) {
      std::remove(tmp.c_str());
      std::lock_guard<std::mutex> lock(mutex_);
      fail(std::current_exception(), job.index);
      continue;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    complete_[job.index] = 1;
    while (written_ < static_cast<long>(complete_.size()) && complete_[written_]) ++written_;
    try {
      if (std::chrono::steady_clock::now() - index_time_ > std::chrono::milliseconds(200)) write_index();
    } catch (...) {
      fail(std::current_exception(), written_);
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
  std::unique_lock<std::mutex> lock(mutex_);
  // At most one frame waiting per drawing thread: the poses are not copied ahead of the drawing.
  cv_.wait(lock, [&] { return jobs_.size() < drawers_.size() || error_; });
  // A failure stops the frames: the ones queued before the first that failed are still written.
  if (error_) std::rethrow_exception(error_);
  if (finished_) throw std::logic_error("FrameWriter::frame after finish()");
  if (settings_.mode == render::FrameSettings::CameraMode::Fixed && !settings_.camera_placed)
    render::place_camera(settings_, render::build_scene(model_, X_WL));
  times_.push_back(t);
  complete_.push_back(0);
  jobs_.push_back({count_, t, X_WL, channel, settings_.camera, settings_.camera_placed});
  ++count_;
  cv_.notify_all();
}

void FrameWriter::finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    finished_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : drawers_)
    if (t.joinable()) t.join();
  if (encoder_.joinable()) encoder_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  if (error_) {
    // Frames after the first one missing are not listed: removed, so that every frame file is.
    for (long k = written_; k < count_; ++k)
      if (complete_[k]) std::remove(frame_path(k).c_str());
  }
  try {
    indexed_ = -1;  // written once more, whatever the throttle says
    write_index();
  } catch (...) {
    if (!error_) error_ = std::current_exception();
  }
  if (error_) std::rethrow_exception(error_);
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
