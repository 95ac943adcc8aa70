// FrameWriter and FrameSink (loopsim::app): body poses rendered off-screen (OSMesa) to numbered
// PNG files on their own clock (render.fps of simulated time), with frames/index.csv (frame,
// time); used by `loopsim run` (as an output sink) and `loopsim render` (from bodies.csv).
//
// frame() only queues the poses: frames are drawn by drawing threads, each with its own GL
// context and renderer (two where the machine has two cores or more and frames are up to a
// megapixel), and encoded and written by one more thread. llvmpipe draws a frame in two phases that do not overlap within one context:
// the calling thread transforms and bins the triangles, then its rasterizer threads shade the
// tiles while the caller waits for the read-back; with a second context, in a copy of Mesa of its
// own (render/gl_context.hpp: instances), one frame's binning, read-back and PNG run while the
// other's tiles are shaded (README, rendering: 0.8× the wall time of one thread on the J-turn, the
// same CPU time).
// Frames are byte-identical whichever thread draws them (tests/app). A new file per frame, no
// fsync. Each PNG is written to a temporary name and renamed when complete, and index.csv
// (replaced by temp and rename at most every 0.2 s of wall time, and at finish()) lists the
// frames written so far without a gap — so that a killed run leaves only whole frames, each listed
// or about to be. A failed draw or write stops the frames at the earliest frame that failed: it is
// thrown by the next frame() and by finish(), the frames before it are still written, and those
// after it removed, so that the index lists every frame file.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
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
  // Creates DIR/frames (emptied of earlier frame_*.png) and the drawing threads' GL contexts (a
  // context that cannot be made throws here). draw_threads 0: two where the hardware has two
  // threads or more and a frame has at most 2²⁰ pixels (frame_writer.cpp: where they pay), else one.
  FrameWriter(const Model& model, const render::FrameSettings& settings, const std::filesystem::path& dir,
              int draw_threads = 0);
  ~FrameWriter();  // finish()
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Queues the frame at time t from the link poses; `channel` is the overlay value (NaN: none).
  // Throws what stopped an earlier frame (a draw or a write that failed).
  void frame(double t, const std::vector<Transform>& X_WL, double channel);
  // Waits for every queued frame to be drawn and written, writes index.csv; idempotent; throws
  // what stopped the frames.
  void finish();
  long frames() const { return count_; }
  int draw_threads() const { return static_cast<int>(drawers_.size()); }
  const std::filesystem::path& folder() const { return frames_dir_; }

 private:
  struct Job {
    long index;
    double t;
    std::vector<Transform> X_WL;
    double channel;
    render::Camera camera;  // the settings' camera as placed when the frame was queued
    bool camera_placed;
  };
  struct Encoded {
    long index;
    render::Image image;
  };
  const Model& model_;
  render::FrameSettings settings_;  // its fixed camera placed by frame() (under mutex_)
  std::filesystem::path frames_dir_;
  long count_ = 0;
  // index.csv: the times of the frames; which are complete on disk, and how many without a gap.
  std::vector<double> times_;
  std::vector<char> complete_;
  long written_ = 0, indexed_ = 0;
  std::chrono::steady_clock::time_point index_time_{};
  void write_index();  // under mutex_
  std::string frame_path(long index) const;
  // Drawing threads take jobs_ (at most one waiting per thread); the encoder takes encoded_ (at most
  // four images waiting: with one more per drawing thread and the one being encoded, at most seven
  // frame images are in memory with two drawing threads). error_ is the failure of the earliest frame that failed, stop_at_ that
  // frame (−1: a renderer could not be made): frames from it on are neither drawn nor written,
  // and frame() throws error_; the frames before it are still drawn and written.
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::deque<Encoded> encoded_;
  int drawing_ = 0;       // drawing threads still running
  int ready_ = 0;         // drawing threads whose renderer is made (or failed)
  std::exception_ptr error_;
  long stop_at_ = std::numeric_limits<long>::max();
  bool finished_ = false;  // no more jobs: the drawing threads end when jobs_ is empty
  std::vector<std::thread> drawers_;
  std::thread encoder_;
  void draw_loop(int k);  // drawing thread k, its context in instance k (gl_context.hpp)
  void encode_loop();
  void fail(std::exception_ptr e, long index);  // frame `index` failed; under mutex_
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
