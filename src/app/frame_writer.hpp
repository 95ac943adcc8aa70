// FrameWriter and FrameSink (loopsim::app): body poses rendered off-screen (OSMesa) to numbered
// PNG files on their own clock (render.fps of simulated time), with frames/index.csv (frame,
// time); used by `loopsim run` (as an output sink) and `loopsim render` (from bodies.csv). PNG
// encoding and writing run on a second thread, overlapped with drawing; a new file per frame, no
// fsync. Each PNG is written to a temporary name and renamed when complete, and index.csv is
// replaced (temp and rename) as frames complete — at most every 0.2 s of wall time, and at
// finish() — so that a killed run leaves only whole frames, each listed or about to be.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "model/model.hpp"
#include "render/draw_list.hpp"
#include "render/frame_settings.hpp"
#include "render/renderer.hpp"
#include "sim/simulation.hpp"

namespace loopsim {

class FrameWriter {
 public:
  // Creates DIR/frames (emptied of earlier frame_*.png) and the GL context.
  FrameWriter(const Model& model, const render::FrameSettings& settings, const std::filesystem::path& dir);
  ~FrameWriter();  // finish()
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Draws the frame at time t from the link poses; `channel` is the overlay value (NaN: none).
  void frame(double t, const std::vector<Transform>& X_WL, double channel);
  void finish();  // waits for the encoder, writes index.csv; idempotent; throws OutputError
  long frames() const { return count_; }
  const std::filesystem::path& folder() const { return frames_dir_; }

 private:
  const Model& model_;
  render::FrameSettings settings_;
  std::filesystem::path frames_dir_;
  std::unique_ptr<render::Renderer> renderer_;
  int follow_link_ = -1;
  long count_ = 0;
  // index.csv: the times of the frames, and how many of them are complete on disk.
  std::vector<double> times_;
  long written_ = 0, indexed_ = 0;
  std::chrono::steady_clock::time_point index_time_{};
  void write_index();  // under mutex_
  // Encoder thread: a bounded queue of (path, image).
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::pair<std::string, render::Image>> queue_;
  bool done_ = false;
  std::string error_;
  std::thread encoder_;
  void encode_loop();
};

// An OutputSink that renders every 1/fps of simulated time.
class FrameSink : public OutputSink {
 public:
  FrameSink(const Model& model, FrameWriter& writer, double fps, const std::string& channel);
  double period() const override { return 1.0 / fps_; }
  void sample(double t, const VecX& q, const VecX& v, const VecX& z) override;

 private:
  const Model& model_;
  FrameWriter& writer_;
  double fps_;
  int channel_joint_ = -1;
  bool channel_rate_ = false;
  double reference_;
};

// `ffmpeg` on the PATH: frames → DIR/video.mp4 (returns a one-line status for the report).
std::string write_video(const std::filesystem::path& dir, double fps);

}  // namespace loopsim
