#include "surgsync/online/online_recorder.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>

#include "online_recorder_internal.h"
#include "surgsync/online/thread_priority.h"
#include "surgsync/recorder/calibration_io.h"
#include "surgsync/recorder/conversions.h"
#include "surgsync/recorder/file_io.h"
#include "surgsync/recorder/meta_data.h"
#include "surgsync/recorder/time_units.h"

namespace fs = std::filesystem;

namespace surgsync {
namespace online {

using detail::kSyncPeriod;
using detail::nowNs;
using detail::recorderVersion;
using recorder::SampleKind;
using recorder::StreamSpec;

namespace {

constexpr int kWriterNice = 10;  // writer threads' nice value (below the callbacks and the publisher)

}  // namespace

OnlineRecorder::OnlineRecorder(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(nh), private_nh_(private_nh) {}

OnlineRecorder::~OnlineRecorder() {
  // Normal runs have joined everything in finish(); this covers early exits.
  sync_running_ = false;
  if (sync_thread_.joinable()) sync_thread_.join();
  if (queue_) queue_->close();
  for (std::thread& writer : writers_) {
    if (writer.joinable()) writer.join();
  }
}

bool OnlineRecorder::configure() {
  std::string error;
  if (!readOnlineConfig(private_nh_, &config_, &error)) {
    ROS_FATAL("online_recorder: %s", error.c_str());
    return false;
  }
  streams_ = recorder::buildStreams(config_.common.streams);
  std::vector<SyncStreamOptions> options;
  for (const StreamSpec& spec : streams_) {
    SyncStreamOptions o;
    o.name = spec.id;
    o.required = true;
    o.tolerance_ns = recorder::msToNs(config_.tolerance_ms);
    if (spec.kind == SampleKind::kContact) {
      o.mode = StreamMode::kHeld;
      o.required = false;
      o.tolerance_ns = recorder::msToNs(config_.contact_max_age_ms);
    } else if (spec.camera_row && spec.camera_row->id == recorder::CameraId::kSide) {
      // The side camera has its own tolerance but is required per frame once configured: every
      // per-frame folder of a raw clip must hold the same indices, so a frame cannot lack it.
      o.tolerance_ns = recorder::msToNs(config_.side_tolerance_ms);
    }
    options.push_back(o);
    if (spec.arm_row && std::string(spec.arm_row->topic_suffix) == "measured_js") {
      measured_js_stream_[spec.arm] = static_cast<size_t>(spec.index);
    }
  }
  policy_ = std::make_unique<Policy>(options, recorder::secToNs(config_.buffer_span_s),
                                     recorder::msToNs(config_.arrival_wait_ms),
                                     recorder::msToNs(config_.max_stamp_lead_ms));
  queue_ = std::make_unique<PacketQueue<Packet>>(static_cast<size_t>(config_.queue_size));
  PngBackend backend = PngBackend::kFast;
  parsePngBackend(config_.png_encoder, &backend);
  if (backend == PngBackend::kFast) {
    png_effort_ = std::make_unique<PngEffortControl>(config_.png_effort, config_.min_png_effort,
                                                     config_.adaptive_png_effort, queue_->capacity());
  }
  // Write the effective defaults back so `rosparam get` shows what is used.
  private_nh_.setParam("tolerance_ms", config_.tolerance_ms);
  private_nh_.setParam("writer_threads", config_.writer_threads);
  private_nh_.setParam("png_compression", config_.png_compression);
  ROS_INFO("online_recorder: %zu streams, tolerance %.1f ms, %d writer threads, PNG %s level %d",
           streams_.size(), config_.tolerance_ms, config_.writer_threads,
           config_.png_encoder.c_str(), config_.png_compression);
  return true;
}

// The clip folder with what is known at start (meta data, hand-eye files).
bool OnlineRecorder::createClip(std::string* error) {
  recorder::JpegDecodeMethod jpeg_decode = recorder::JpegDecodeMethod::kAccurate;
  recorder::parseJpegDecodeMethod(config_.jpeg_decode, &jpeg_decode);  // validated at start
  clip_ = std::make_unique<ClipWriter>(streams_, jpeg_decode);
  if (!clip_->open(config_.common.data_root, config_.dataset, error)) {
    return false;
  }
  if (!clip_->writeJson("meta_data.json", recorder::metaDataJson(config_.common.meta, recorderVersion()),
                        error)) {
    return false;
  }
  if (!config_.common.hand_eye_dir.empty()) {
    const int copied = recorder::copyFilesWithSuffix(
        config_.common.hand_eye_dir, (fs::path(clip_->clipDir()) / "hand_eye_calibration").string(),
        ".json", error);
    if (copied < 0) {
      return false;
    }
    ROS_INFO("online_recorder: copied %d hand-eye file(s) from %s", copied,
             config_.common.hand_eye_dir.c_str());
  }
  return true;
}

bool OnlineRecorder::start() {
  std::string error;
  if (config_.write && !createClip(&error)) {
    ROS_FATAL("online_recorder: %s", error.c_str());
    return false;
  }
  // Configured calibration files win over camera_info (validated to have left.yaml/right.yaml).
  if (clip_ && !config_.common.calibration_dir.empty() && !copyConfiguredCalibration(&error)) {
    ROS_FATAL("online_recorder: %s", error.c_str());
    return false;
  }
  recorder::SubscriberCallbacks callbacks;
  callbacks.on_kinematic = [this](const StreamSpec& s, recorder::KinematicSample&& k) {
    onSample(s, recorder::Sample(std::move(k)));
  };
  callbacks.on_image = [this](const StreamSpec& s, recorder::ImageFrame&& f) {
    // Matched on the capture time: header stamp - the camera's latency (camera_latency.h).
    f.latency_ns = config_.common.latencyNsOf(s.id);
    f.stamp_ns -= f.latency_ns;
    {
      std::lock_guard<std::mutex> lock(calibration_mutex_);
      image_size_.emplace(s.index, f.size());  // compressed: from the JPEG header
    }
    onSample(s, recorder::Sample(std::move(f)));
  };
  callbacks.on_contact = [this](const StreamSpec& s, recorder::ContactSample&& c) {
    onSample(s, recorder::Sample(std::move(c)));
  };
  callbacks.on_camera_info = [this](const StreamSpec& s, const recorder::CameraCalibration& c) {
    onCameraInfo(s, c);
  };
  subscribers_ = std::make_unique<recorder::SubscriberSet>(nh_, streams_, callbacks);
  started_ns_ = nowNs();
  started_wall_ = std::chrono::steady_clock::now();
  if (clip_) {
    for (int i = 0; i < config_.writer_threads; ++i) writers_.emplace_back(&OnlineRecorder::writerLoop, this);
  }
  if (config_.publish_synced) {
    synced_ = std::make_unique<SyncedPublisher>(private_nh_, streams_, config_.common.streams.arms,
                                                static_cast<size_t>(config_.synced_queue_size),
                                                config_.realtime_priority);
    ROS_INFO("online_recorder: publishing every packet on %s/synced", private_nh_.getNamespace().c_str());
  }
  sync_running_ = true;
  sync_thread_ = std::thread(&OnlineRecorder::syncLoop, this);
  subscribers_->start(config_.common.no_data_warning_s);
  last_status_ = started_wall_;
  const std::string uncalibrated = recorder::uncalibratedWarning(config_.common.camera_latency);
  if (!uncalibrated.empty()) ROS_WARN("online_recorder: %s", uncalibrated.c_str());
  if (clip_) {
    ROS_INFO("online_recorder: recording into %s", clip_->clipDir().c_str());
  } else {
    ROS_INFO("online_recorder: write false: matching and publishing only, no clip is written");
  }
  return true;
}

void OnlineRecorder::onSample(const StreamSpec& spec, recorder::Sample&& sample) {
  const int64_t stamp_ns = recorder::stampOf(sample);
  const int64_t receive_ns = recorder::receiveTimeOf(sample);
  const size_t stream = static_cast<size_t>(spec.index);
  bool accepted = false;
  bool may_decide = false;
  SyncStreamStats before;
  SyncStreamStats after;
  {
    std::lock_guard<std::mutex> lock(policy_mutex_);
    latest_receive_ns_ = std::max(latest_receive_ns_, receive_ns);
    before = policy_->stats().streams[stream];
    accepted = policy_->add(stream, stamp_ns, std::move(sample), receive_ns);
    after = policy_->stats().streams[stream];
    may_decide = accepted && policy_->mayDecide(stream, stamp_ns);
  }
  if (may_decide) {  // the matching thread wakes for the samples that can decide, not for all
    {
      std::lock_guard<std::mutex> wake_lock(sync_wake_mutex_);
      sample_arrived_ = true;
    }
    sync_wake_.notify_one();
  }
  if (accepted) {
    if (after.ahead > before.ahead) {
      ROS_WARN_THROTTLE(5.0, "%s: sample stamped %.0f ms ahead of its arrival, beyond the stream's "
                        "usual lead (kept; counted as stamped_ahead)", spec.topic.c_str(),
                        recorder::nsToMs(stamp_ns - receive_ns));
    } else if (after.out_of_order > before.out_of_order) {
      ROS_WARN_THROTTLE(5.0, "%s: sample arrived after a newer one (out of order; counted)",
                        spec.topic.c_str());
    }
  } else if (stamp_ns == 0) {
    ROS_WARN_THROTTLE(5.0, "%s: message with header stamp 0 (invalid data) ignored",
                      spec.topic.c_str());
  } else if (after.duplicate_stamps > before.duplicate_stamps) {
    ROS_WARN_THROTTLE(5.0, "%s: sample with a stamp already received ignored (duplicate; counted)",
                      spec.topic.c_str());
  } else if (after.stamp_jumps > before.stamp_jumps) {
    ROS_WARN_THROTTLE(5.0, "%s: sample stamped %.0f ms ahead of its arrival ignored (clock jump; "
                      "counted; ~max_stamp_lead_ms %.0f)", spec.topic.c_str(),
                      recorder::nsToMs(stamp_ns - receive_ns), config_.max_stamp_lead_ms);
  }
}

void OnlineRecorder::onCameraInfo(const StreamSpec& spec, const recorder::CameraCalibration& info) {
  {
    std::lock_guard<std::mutex> lock(calibration_mutex_);
    camera_info_[spec.index] = info;
    camera_info_[spec.index].camera_name = spec.id;
  }
  // Written as soon as it is known (and when it changes), not only at finalize: a clip cut short
  // by a crash keeps its calibration.
  std::string error;
  if (clip_ && config_.common.calibration_dir.empty() && !writeCalibrationFromCameraInfo(false, &error)) {
    ROS_ERROR_THROTTLE(5.0, "online_recorder: %s", error.c_str());
  }
}

void OnlineRecorder::syncLoop() {
  // Snapshots of each arm's measured_js sample count over the last second give the observed
  // publishing rate (measured_frequency); available after kMinRateWindow.
  constexpr std::chrono::milliseconds kMinRateWindow(50);
  using Clock = std::chrono::steady_clock;
  std::deque<std::pair<Clock::time_point, std::map<std::string, uint64_t>>> snapshots;
  std::string realtime_error;
  if (!setThisThreadRealtime(config_.realtime_priority, &realtime_error)) {
    ROS_WARN("online_recorder: matching thread at normal priority: %s; the live packets' tail "
             "latency grows on a loaded machine (docs/online_recording.md#thread-priorities)",
             realtime_error.c_str());
  }
  while (sync_running_) {
    std::vector<Policy::Match> matches;
    int64_t decided_after_ns = 0;
    {
      std::lock_guard<std::mutex> lock(policy_mutex_);
      decided_after_ns = latest_receive_ns_;
      // The policy's clock is the arrival time of the newest message delivered so far, not the
      // wall clock: when the process stalls (loaded machine), messages wait in the subscriber
      // queues and no reference is decided before they have been handed over.
      matches = policy_->process(latest_receive_ns_);
      const Clock::time_point now = Clock::now();
      std::map<std::string, uint64_t> added;
      for (const auto& [arm, stream] : measured_js_stream_) {
        added[arm] = policy_->stats().streams[stream].added;
      }
      snapshots.emplace_back(now, added);
      while (now - snapshots.front().first > std::chrono::seconds(1)) snapshots.pop_front();
      const auto window = now - snapshots.front().first;
      if (window >= kMinRateWindow) {
        const double window_s = std::chrono::duration<double>(window).count();
        for (const auto& [arm, count] : added) {
          measured_frequency_hz_[arm] =
              static_cast<double>(count - snapshots.front().second[arm]) / window_s;
        }
      }
    }
    emit(std::move(matches), decided_after_ns);
    // Woken by each arriving sample that may decide a reference (a decision follows its arrival
    // at once: the live packets' latency), else every kSyncPeriod (deadlines).
    std::unique_lock<std::mutex> wake_lock(sync_wake_mutex_);
    sync_wake_.wait_for(wake_lock, kSyncPeriod, [this] { return sample_arrived_; });
    sample_arrived_ = false;
  }
}

void OnlineRecorder::emit(std::vector<Policy::Match>&& matches, int64_t decided_after_ns) {
  if (matches.empty()) return;
  const int64_t decided_ns = nowNs();
  for (Policy::Match& match : matches) {
    Packet packet;
    packet.seq = next_seq_++;
    packet.reference_ns = match.reference_ns;
    packet.measured_frequency_hz = measured_frequency_hz_;
    packet.samples.resize(match.samples.size());
    double worst_ms = 0.0;
    std::string worst_stream;
    for (size_t s = 0; s < match.samples.size(); ++s) {
      if (!match.samples[s]) continue;
      if (s > 0 && streams_[s].kind != SampleKind::kContact) {
        const double latency_ms = recorder::nsToMs(std::llabs(match.samples[s]->stamp_ns - match.reference_ns));
        if (latency_ms >= worst_ms) {
          worst_ms = latency_ms;
          worst_stream = streams_[s].id;
        }
      }
      packet.samples[s] = std::move(match.samples[s]->payload);
    }
    {
      std::lock_guard<std::mutex> lock(results_mutex_);
      if (worst_ms >= worst_latency_ms_) {
        worst_latency_ms_ = worst_ms;
        worst_latency_stream_ = worst_stream;
      }
    }
    if (synced_) synced_->offer(packet, decided_after_ns, decided_ns);
    if (!clip_) continue;  // write false: published only
    std::optional<Packet> dropped = queue_->push(std::move(packet));
    if (dropped) {
      ROS_WARN_THROTTLE(2.0, "online_recorder: writer queue full (%zu packets): dropped the oldest "
                        "unwritten packet; lower png_compression or raise writer_threads",
                        queue_->capacity());
    }
  }
}

void OnlineRecorder::writerLoop() {
  // The writers are the bulk of the CPU; below normal priority they take what receiving, matching
  // and publishing ~synced leave (those must not wait behind a PNG), and the adaptive effort and
  // the queue absorb the difference.
  std::string nice_error;
  if (!setThisThreadNice(kWriterNice, &nice_error)) {
    ROS_WARN_ONCE("online_recorder: writer threads at normal priority (%s)", nice_error.c_str());
  }
  PngBackend backend = PngBackend::kFast;
  parsePngBackend(config_.png_encoder, &backend);
  PngEncoder encoder(backend, png_effort_ ? config_.png_effort : config_.png_compression);
  while (std::optional<Packet> packet = queue_->pop()) {
    if (png_effort_) {
      const int before = png_effort_->current();
      encoder.setLevel(png_effort_->effortFor(queue_->size()));
      if (encoder.level() < before) {
        ROS_WARN_THROTTLE(2.0, "online_recorder: writers behind (queue %zu/%zu): PNG effort lowered "
                          "to %d (larger files, no packet dropped; counted)", queue_->size(),
                          queue_->capacity(), encoder.level());
      }
    }
    NonFiniteCounter non_finite;
    uint64_t bytes = 0;
    std::string error;
    bool disk_full = false;
    {
      std::lock_guard<std::mutex> lock(results_mutex_);
      disk_full = !disk_full_.empty();
    }
    // After a full disk nothing more is tried: the packets left are counted as not written.
    const bool ok = !disk_full && clip_->writeFrame(*packet, &encoder, &non_finite, &bytes, &error);
    FrameStamps stamps;
    stamps.reference_ns = packet->reference_ns;
    stamps.stamps_ns.assign(packet->samples.size(), 0);
    for (size_t s = 0; s < packet->samples.size(); ++s) {
      if (packet->samples[s]) stamps.stamps_ns[s] = recorder::stampOf(*packet->samples[s]);
    }
    std::lock_guard<std::mutex> lock(results_mutex_);
    bytes_written_ += bytes;
    non_finite_values_ += non_finite.count;
    if (ok) {
      if (png_effort_) png_effort_->countWritten(encoder.level());
      written_[packet->seq] = std::move(stamps);
    } else {
      ++write_failures_;
      if (disk_full) continue;
      if (recorder::isDiskFullError(error) && disk_full_.empty()) {
        disk_full_ = "disk full: " + error;
        ROS_ERROR("online_recorder: %s: stopping the recording (the complete frames are kept)",
                  disk_full_.c_str());
      } else {
        ROS_ERROR_THROTTLE(2.0, "online_recorder: frame %llu not written: %s",
                           static_cast<unsigned long long>(packet->seq), error.c_str());
      }
    }
  }
}

void OnlineRecorder::printStatus(double elapsed_s) {
  uint64_t written = 0;
  double worst_ms = 0.0;
  std::string worst_stream;
  {
    std::lock_guard<std::mutex> lock(results_mutex_);
    written = written_.size();
    worst_ms = worst_latency_ms_;
    worst_stream = worst_latency_stream_;
    worst_latency_ms_ = 0.0;
    worst_latency_stream_.clear();
  }
  uint64_t match_drops = 0;
  {
    std::lock_guard<std::mutex> lock(policy_mutex_);
    match_drops = policy_->stats().dropped;
  }
  const double rate = static_cast<double>(written - written_at_last_status_) / elapsed_s;
  written_at_last_status_ = written;
  ROS_INFO("online_recorder: %.1f packets/s written (%llu total), queue %zu/%zu, drops: %llu "
           "match + %llu queue, worst latency %.2f ms%s%s",
           rate, static_cast<unsigned long long>(written), queue_->size(), queue_->capacity(),
           static_cast<unsigned long long>(match_drops),
           static_cast<unsigned long long>(queue_->droppedCount()), worst_ms,
           worst_stream.empty() ? "" : " ", worst_stream.c_str());
}

std::string OnlineRecorder::failure() {
  std::lock_guard<std::mutex> lock(results_mutex_);
  return disk_full_;
}

void OnlineRecorder::logStatus() {
  if (config_.status_period_s <= 0.0) return;  // 0: no status lines (as the raw logger)
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - last_status_).count();
  if (elapsed_s < config_.status_period_s) return;
  printStatus(elapsed_s);
  last_status_ = now;
}

}  // namespace online
}  // namespace surgsync
