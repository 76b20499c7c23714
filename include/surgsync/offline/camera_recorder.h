// One camera of the raw logger: frames are queued by the ROS callback (no copy, no encoding on the
// callback thread) and encoded by a worker thread into one video file plus its timetable. The queue
// is bounded; a frame that finds it full is dropped, counted and reported through `on_drop`.
// A compressed frame (JPEG from the camera) goes to VideoEncoder::writeJpeg: the mjpeg codec
// stores its bytes unchanged, ffv1 decodes it first.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "surgsync/offline/json_lines_writer.h"
#include "surgsync/offline/video_encoder.h"
#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace offline {

enum class FrameDropReason { QueueFull, SizeChanged, EncoderError, UndecodableJpeg };
const char* frameDropReasonName(FrameDropReason reason);

struct CameraRecorderOptions {
  std::string camera;            // stream name, e.g. "left": files <camera><ext>, <camera>_timetable.json
  std::string video_path;        // full path of the video file
  std::string timetable_path;    // meta/<camera>_timetable.json
  std::string dropped_path;      // meta/<camera>_dropped.json: one entry per dropped frame
  VideoEncoderOptions encoder;
  double nominal_fps = 30.0;     // written into the container header only; stamps come from the timetable
  size_t queue_capacity = 30;
};

// Frames that never reached the recorder (lost before it: publisher or subscriber queue, network),
// estimated from the gaps in the header stamps: a gap of n periods hides n - 1 frames (the period
// is the 10th percentile of the intervals). A lower bound when nearly every frame is lost.
uint64_t estimateMissingFrames(const std::vector<int64_t>& stamps_ns);

struct CameraRecorderStats {
  uint64_t frames_received = 0;
  uint64_t frames_written = 0;
  uint64_t frames_dropped = 0;
  uint64_t bytes_written = 0;
  int64_t first_stamp_ns = 0;
  int64_t last_stamp_ns = 0;
  int64_t encode_time_ns = 0;  // worker wall time spent encoding and writing
  uint64_t frames_missing_upstream = 0;  // estimateMissingFrames over the written stamps (at stop)
  size_t max_queue_depth = 0;
  int width = 0;
  int height = 0;
};

class CameraRecorder {
 public:
  // on_drop runs on the thread that dropped the frame; it must be cheap (throttled logging).
  using DropCallback = std::function<void(const std::string& camera, FrameDropReason reason,
                                          int64_t stamp_ns, uint64_t dropped_so_far)>;
  using ErrorCallback = std::function<void(const std::string& camera, const std::string& message)>;

  // The encoder comes from options.encoder (makeVideoEncoder); throws std::invalid_argument for a
  // bad codec or queue capacity and std::runtime_error when a file cannot be created.
  CameraRecorder(CameraRecorderOptions options, DropCallback on_drop, ErrorCallback on_error);
  // With an encoder of the caller's (tests use one that blocks, to fill the queue on purpose).
  CameraRecorder(CameraRecorderOptions options, std::unique_ptr<VideoEncoder> encoder,
                 DropCallback on_drop, ErrorCallback on_error);
  ~CameraRecorder();
  CameraRecorder(const CameraRecorder&) = delete;
  CameraRecorder& operator=(const CameraRecorder&) = delete;

  // Called from the subscriber thread; never blocks on encoding.
  void push(recorder::ImageFrame frame);
  // Encodes everything still queued, closes the video and finalizes the timetable; idempotent.
  void stop();
  CameraRecorderStats stats() const;
  const CameraRecorderOptions& options() const { return options_; }

 private:
  void run();
  void encode(const recorder::ImageFrame& frame);
  void drop(FrameDropReason reason, int64_t stamp_ns);

  CameraRecorderOptions options_;
  DropCallback on_drop_;
  ErrorCallback on_error_;
  std::unique_ptr<VideoEncoder> encoder_;
  JsonLinesWriter timetable_;
  JsonLinesWriter dropped_;

  mutable std::mutex mutex_;
  std::condition_variable queue_changed_;
  std::deque<recorder::ImageFrame> queue_;
  bool stopping_ = false;
  bool encoder_failed_ = false;
  bool drop_list_failed_ = false;  // <camera>_dropped.json could not be written (disk full): not retried
  CameraRecorderStats stats_;
  std::vector<int64_t> written_stamps_ns_;  // 8 bytes a frame: 1.7 MB per hour at 60 Hz
  std::thread worker_;
};

}  // namespace offline
}  // namespace surgsync
