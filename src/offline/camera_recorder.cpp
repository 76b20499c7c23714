#include "surgsync/offline/camera_recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace surgsync {
namespace offline {

const char* frameDropReasonName(FrameDropReason reason) {
  switch (reason) {
    case FrameDropReason::QueueFull:
      return "queue_full";
    case FrameDropReason::SizeChanged:
      return "size_changed";
    case FrameDropReason::EncoderError:
      return "encoder_error";
    case FrameDropReason::UndecodableJpeg:
      return "undecodable_jpeg";
  }
  return "unknown";
}

uint64_t estimateMissingFrames(const std::vector<int64_t>& stamps_ns) {
  if (stamps_ns.size() < 3) return 0;
  std::vector<int64_t> intervals;
  intervals.reserve(stamps_ns.size() - 1);
  for (size_t i = 1; i < stamps_ns.size(); ++i) intervals.push_back(stamps_ns[i] - stamps_ns[i - 1]);
  // The 10th percentile, not the median: when most frames are lost, the median gap is itself several
  // periods, while the shortest gaps still show the true period (plus jitter).
  std::vector<int64_t> sorted = intervals;
  const size_t rank = sorted.size() / 10;
  std::nth_element(sorted.begin(), sorted.begin() + rank, sorted.end());
  const double period_ns = static_cast<double>(sorted[rank]);
  if (period_ns <= 0) return 0;
  uint64_t missing = 0;
  for (int64_t interval : intervals) {
    const long long periods = std::llround(static_cast<double>(interval) / period_ns);
    if (periods > 1) missing += static_cast<uint64_t>(periods - 1);
  }
  return missing;
}

namespace {
int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

CameraRecorder::CameraRecorder(CameraRecorderOptions options, DropCallback on_drop, ErrorCallback on_error)
    : CameraRecorder(options, makeVideoEncoder(options.encoder), std::move(on_drop), std::move(on_error)) {}

CameraRecorder::CameraRecorder(CameraRecorderOptions options, std::unique_ptr<VideoEncoder> encoder,
                               DropCallback on_drop, ErrorCallback on_error)
    : options_(std::move(options)),
      on_drop_(std::move(on_drop)),
      on_error_(std::move(on_error)),
      encoder_(std::move(encoder)),
      timetable_(options_.timetable_path),
      dropped_(options_.dropped_path) {
  if (options_.queue_capacity == 0) throw std::invalid_argument("queue_capacity must be at least 1");
  worker_ = std::thread(&CameraRecorder::run, this);
}

CameraRecorder::~CameraRecorder() {
  try {
    stop();
  } catch (const std::exception&) {
    // A destructor cannot report; stop() is called explicitly on every normal path.
  }
}

void CameraRecorder::push(recorder::ImageFrame frame) {
  FrameDropReason reason;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return;  // late frames after stop are not part of the recording
    ++stats_.frames_received;
    if (queue_.size() < options_.queue_capacity && !encoder_failed_) {
      queue_.push_back(std::move(frame));
      if (queue_.size() > stats_.max_queue_depth) stats_.max_queue_depth = queue_.size();
      queue_changed_.notify_one();
      return;
    }
    reason = encoder_failed_ ? FrameDropReason::EncoderError : FrameDropReason::QueueFull;
  }
  drop(reason, frame.stamp_ns);
}

void CameraRecorder::drop(FrameDropReason reason, int64_t stamp_ns) {
  uint64_t dropped_so_far;
  bool list_failed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    dropped_so_far = ++stats_.frames_dropped;
    list_failed = drop_list_failed_;
  }
  // Runs on callback threads too: a write error (disk full) must not escape; reported once.
  if (!list_failed) {
    try {
      dropped_.append({{"timestamp_ns", stamp_ns}, {"reason", frameDropReasonName(reason)}});
    } catch (const std::exception& error) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        drop_list_failed_ = true;
      }
      if (on_error_) on_error_(options_.camera, error.what());
    }
  }
  if (on_drop_) on_drop_(options_.camera, reason, stamp_ns, dropped_so_far);
}

void CameraRecorder::run() {
  for (;;) {
    recorder::ImageFrame frame;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      queue_changed_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      frame = std::move(queue_.front());
      queue_.pop_front();
    }
    encode(frame);
  }
}

void CameraRecorder::encode(const recorder::ImageFrame& frame) {
  const int64_t started_ns = steadyNowNs();
  if (encoder_failed_) {  // only this thread sets it
    drop(FrameDropReason::EncoderError, frame.stamp_ns);
    return;
  }
  const cv::Size size = frame.size();  // a compressed frame's from its JPEG header
  try {
    if (stats_.frames_written == 0) {
      encoder_->open(options_.video_path, size.width, size.height, options_.nominal_fps);
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.width = size.width;
      stats_.height = size.height;
    }
    if (size.width != stats_.width || size.height != stats_.height) {
      drop(FrameDropReason::SizeChanged, frame.stamp_ns);
      return;
    }
    EncodedFrameLocation location;
    try {
      location = frame.isCompressed() ? encoder_->writeJpeg(frame.jpeg_data, frame.jpeg_size)
                                      : encoder_->write(frame.bgr);
    } catch (const FrameDecodeError&) {
      drop(FrameDropReason::UndecodableJpeg, frame.stamp_ns);  // this frame only
      return;
    }
    nlohmann::json entry = {{"frame", stats_.frames_written},
                            {"timestamp_ns", frame.stamp_ns},
                            {"receive_ns", frame.receive_ns}};
    if (location.byte_offset >= 0) {
      entry["byte_offset"] = location.byte_offset;
      entry["byte_size"] = location.byte_size;
    }
    // The frame's bytes are in the kernel before its timetable line: a crash can leave a frame
    // without a line (cut by the reader), never a line without its frame.
    timetable_.append(entry);
    std::lock_guard<std::mutex> lock(mutex_);
    if (stats_.frames_written == 0) stats_.first_stamp_ns = frame.stamp_ns;
    stats_.last_stamp_ns = frame.stamp_ns;
    written_stamps_ns_.push_back(frame.stamp_ns);
    ++stats_.frames_written;
    stats_.bytes_written = encoder_->bytesWritten();
    stats_.encode_time_ns += steadyNowNs() - started_ns;
  } catch (const std::exception& error) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      encoder_failed_ = true;
    }
    if (on_error_) on_error_(options_.camera, error.what());
    drop(FrameDropReason::EncoderError, frame.stamp_ns);
  }
}

void CameraRecorder::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && !worker_.joinable()) return;
    stopping_ = true;
  }
  queue_changed_.notify_all();
  if (worker_.joinable()) worker_.join();
  encoder_->close();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.bytes_written = encoder_->bytesWritten();
    stats_.frames_missing_upstream = estimateMissingFrames(written_stamps_ns_);
  }
  timetable_.finalize();
  dropped_.finalize();
}

CameraRecorderStats CameraRecorder::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace offline
}  // namespace surgsync
