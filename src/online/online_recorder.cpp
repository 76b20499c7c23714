#include "surgsync/online/online_recorder.h"

#include <H5public.h>
#include <libdeflate.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>

#include <opencv2/core/version.hpp>
#include <ros/common.h>

#include "surgsync/online/hdf5_export.h"
#include "surgsync/online/latency_stats.h"
#include "surgsync/recorder/calibration_io.h"
#include "surgsync/recorder/conversions.h"
#include "surgsync/recorder/file_io.h"
#include "surgsync/recorder/meta_data.h"
#include "surgsync/recorder/time_units.h"

#ifndef SURGSYNC_VERSION
#define SURGSYNC_VERSION "unknown"
#endif

namespace fs = std::filesystem;

namespace surgsync {
namespace online {

using recorder::SampleKind;
using recorder::StreamSpec;

namespace {

constexpr char kReportFile[] = "recording_report.json";
constexpr std::chrono::milliseconds kSyncPeriod(2);
constexpr int kWriterNice = 10;  // writer threads' nice value (below the callbacks and the publisher)

int64_t nowNs() { return recorder::rosTimeToNs(ros::Time::now()); }

std::string recorderVersion() { return std::string("surgsync ") + SURGSYNC_VERSION + " online_recorder"; }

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
                                                static_cast<size_t>(config_.synced_queue_size));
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
  SyncStreamStats before;
  SyncStreamStats after;
  {
    std::lock_guard<std::mutex> lock(policy_mutex_);
    latest_receive_ns_ = std::max(latest_receive_ns_, receive_ns);
    before = policy_->stats().streams[stream];
    accepted = policy_->add(stream, stamp_ns, std::move(sample), receive_ns);
    after = policy_->stats().streams[stream];
  }
  {
    std::lock_guard<std::mutex> wake_lock(sync_wake_mutex_);
    sample_arrived_ = true;
  }
  sync_wake_.notify_one();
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
    // Woken by each arriving sample (a decision follows its arrival at once: the live packets'
    // latency), else every kSyncPeriod (deadlines).
    std::unique_lock<std::mutex> wake_lock(sync_wake_mutex_);
    sync_wake_.wait_for(wake_lock, kSyncPeriod, [this] { return sample_arrived_; });
    sample_arrived_ = false;
  }
}

void OnlineRecorder::emit(std::vector<Policy::Match>&& matches, int64_t decided_after_ns) {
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
    if (synced_) synced_->offer(packet, decided_after_ns);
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
  // the queue absorb the difference. Linux: a thread's own nice value.
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kWriterNice);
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
  const auto now = std::chrono::steady_clock::now();
  const double elapsed_s = std::chrono::duration<double>(now - last_status_).count();
  if (elapsed_s < config_.status_period_s) return;
  printStatus(elapsed_s);
  last_status_ = now;
}

bool OnlineRecorder::finish(const std::string& reason) {
  // 1. Cut-off: references after it are not recorded; those before it still get their chance to
  //    see the samples that were in flight.
  const int64_t cutoff_ns = nowNs();
  {
    std::lock_guard<std::mutex> lock(policy_mutex_);
    policy_->setCutoff(cutoff_ns);
  }
  ROS_INFO("online_recorder: stopping (%s); finishing matching up to the cut-off stamp",
           reason.c_str());
  const int64_t settle_ns =
      recorder::msToNs(std::max({config_.tolerance_ms, config_.side_tolerance_ms}) +
                       config_.arrival_wait_ms);
  const auto settle_deadline = std::chrono::steady_clock::now() +
                               std::chrono::nanoseconds(settle_ns) + std::chrono::seconds(1);
  while (nowNs() < cutoff_ns + settle_ns && std::chrono::steady_clock::now() < settle_deadline) {
    {
      std::lock_guard<std::mutex> lock(policy_mutex_);
      if (policy_->pendingBeforeCutoff() == 0) break;  // everything before the cut-off decided
    }
    std::this_thread::sleep_for(kSyncPeriod);
  }
  // 2. No more input; decide what is left up to the cut-off.
  subscribers_->shutdown();
  sync_running_ = false;
  sync_thread_.join();
  std::vector<Policy::Match> rest;
  {
    std::lock_guard<std::mutex> lock(policy_mutex_);
    rest = policy_->flush(cutoff_ns);
  }
  emit(std::move(rest), latest_receive_ns_);
  if (synced_) synced_->stop();  // what was admitted is published
  // 3. Drain: every queued packet is written.
  queued_at_stop_ = queue_->size();
  ROS_INFO("online_recorder: writing the %zu queued packets", queued_at_stop_);
  queue_->close();
  for (std::thread& writer : writers_) writer.join();
  writers_.clear();
  if (!clip_) return finishWithoutClip(reason, cutoff_ns);
  // 4. Finalize: drop incomplete frames, renumber, calibration, report, marker.
  std::vector<uint64_t> complete;
  std::vector<FrameStamps> frames;
  {
    std::lock_guard<std::mutex> lock(results_mutex_);
    for (const auto& [seq, stamps] : written_) {
      complete.push_back(seq);
      frames.push_back(stamps);
    }
  }
  // A full disk (possibly hit while draining, after another stop) cuts the clip short: its
  // complete frames are finalized, the marker stays and the report says why.
  const std::string disk_full = failure();
  const bool cut_short = !disk_full.empty();
  const std::string stop_reason =
      cut_short && reason != disk_full ? disk_full + " (after " + reason + ")" : reason;
  std::string error;
  bool ok = clip_->finalize(complete, &error);
  if (!ok) ROS_ERROR("online_recorder: %s", error.c_str());
  if (ok && config_.common.calibration_dir.empty() && !writeCalibrationFromCameraInfo(true, &error)) {
    ROS_ERROR("online_recorder: %s", error.c_str());
    ok = false;
  }
  if (ok && config_.hdf5 && !cut_short) {
    ROS_INFO("online_recorder: writing the HDF5 copy of %zu frames", frames.size());
    if (!exportClipToHdf5(clip_->clipDir(), streams_, &error)) {
      ROS_ERROR("online_recorder: HDF5 copy not written: %s", error.c_str());
      ok = false;
    }
  }
  const nlohmann::json report = buildReport(stop_reason, cut_short, cutoff_ns, frames);
  if (!clip_->writeJson(kReportFile, report, &error)) {
    ROS_ERROR("online_recorder: %s", error.c_str());
    ok = false;
  }
  if (cut_short) {
    if (!clip_->markCutShort(disk_full, &error)) ROS_ERROR("online_recorder: %s", error.c_str());
  } else if (ok && !clip_->markFinished(&error)) {
    ROS_ERROR("online_recorder: %s", error.c_str());
    ok = false;
  }
  const auto& all = report["latency_ms"]["all_topics"];
  ROS_INFO("online_recorder: %s: %zu frames, %.2f +- %.2f Hz, latency %.2f +- %.2f ms "
           "(median %.2f, p99 %.2f, max %.2f); report: %s/%s",
           cut_short ? "clip CUT SHORT (disk full; marked unfinished)"
                     : ok ? "clip finished" : "clip NOT finalized",
           frames.size(),
           report["rate_hz"]["mean"].get<double>(), report["rate_hz"]["std"].get<double>(),
           all["mean"].get<double>(), all["std"].get<double>(), all["median"].get<double>(),
           all["p99"].get<double>(), all["max"].get<double>(), clip_->clipDir().c_str(), kReportFile);
  return ok && !cut_short;
}

// write false: nothing on disk; the report is logged (its live-packet part on one line).
bool OnlineRecorder::finishWithoutClip(const std::string& reason, int64_t cutoff_ns) {
  const nlohmann::json report = buildReport(reason, false, cutoff_ns, {});
  const nlohmann::json& synced = report["synced"];
  ROS_INFO("online_recorder: stopped (%s): %llu references, %llu packets admitted and offered on "
           "~synced: %s", reason.c_str(), static_cast<unsigned long long>(report["references_received"].get<uint64_t>()),
           static_cast<unsigned long long>(report["packets_admitted"].get<uint64_t>()), synced.dump().c_str());
  return true;
}

bool OnlineRecorder::copyConfiguredCalibration(std::string* error) {
  const fs::path calibration_dir = fs::path(clip_->clipDir()) / "camera_calibration";
  for (const char* name : {"left.yaml", "right.yaml", "side.yaml", "stereo_calib_params.json"}) {
    const fs::path from = fs::path(config_.common.calibration_dir) / name;
    std::error_code ec;
    if (!fs::exists(from, ec)) continue;
    fs::copy_file(from, calibration_dir / name, fs::copy_options::overwrite_existing, ec);
    if (ec) {
      *error = "cannot copy " + from.string() + ": " + ec.message();
      return false;
    }
  }
  return true;
}

bool OnlineRecorder::writeCalibrationFromCameraInfo(bool final, std::string* error) {
  std::lock_guard<std::mutex> lock(calibration_mutex_);
  const recorder::CameraCalibration* left = nullptr;
  const recorder::CameraCalibration* right = nullptr;
  for (const StreamSpec& spec : streams_) {
    if (!spec.camera_row || spec.camera_row->id == recorder::CameraId::kSide) continue;
    const auto info = camera_info_.find(spec.index);
    if (info == camera_info_.end()) {
      if (!final) return true;  // not yet: written once every stereo camera_info has arrived
      *error = "no camera_info received on " + spec.info_topic + ": camera_calibration/" +
               spec.id + ".yaml not written (set ~calibration_dir to use calibration files)";
      return false;
    }
    const auto size = image_size_.find(spec.index);
    if (final && size != image_size_.end() &&
        (size->second.width != info->second.width || size->second.height != info->second.height)) {
      ROS_WARN("online_recorder: %s images are %dx%d but its camera_info says %dx%d",
               spec.id.c_str(), size->second.width, size->second.height, info->second.width,
               info->second.height);
    }
    (spec.camera_row->id == recorder::CameraId::kLeft ? left : right) = &info->second;
  }
  if (!left) return true;
  std::vector<std::pair<std::string, std::string>> files = {
      {"camera_calibration/left.yaml",
       recorder::cameraCalibrationYaml(*left, recorder::StereoExtrinsics{})}};
  if (right) {
    files.emplace_back("camera_calibration/right.yaml",
                       recorder::cameraCalibrationYaml(*right, recorder::stereoFromCameraInfo(*left, *right)));
    const nlohmann::json stereo = recorder::stereoCalibParams(*left, *right);
    if (stereo["baseline_m"].get<double>() > 0.0) {
      files.emplace_back("camera_calibration/stereo_calib_params.json", stereo.dump(2) + "\n");
    } else if (final) {
      ROS_WARN("online_recorder: the right camera_info has no baseline (P[0][3] = 0): "
               "stereo_calib_params.json not written");
    }
  }
  for (const auto& [path, text] : files) {
    auto& written = calibration_written_[path];
    if (written == text) continue;
    if (!clip_->writeText(path, text, error)) return false;
    written = text;
  }
  return true;
}

nlohmann::json OnlineRecorder::buildReport(const std::string& stop_reason, bool cut_short,
                                           int64_t cutoff_ns,
                                           const std::vector<FrameStamps>& frames) const {
  using nlohmann::json;
  const OnlineRecorderConfig& c = config_;
  json settings = {
      {"arms", c.common.streams.arms},
      {"camera_ns", c.common.streams.camera_ns},
      {"mono", c.common.streams.mono},
      {"side_camera", c.common.streams.side_camera},
      {"side_ns", c.common.streams.side_ns},
      {"contact_arms", c.common.streams.contact_arms},
      {"data_root", c.common.data_root},
      {"dataset", c.dataset},
      {"calibration_dir", c.common.calibration_dir},
      {"hand_eye_dir", c.common.hand_eye_dir},
      {"duration_s", c.common.duration_s},
      {"tolerance_ms", c.tolerance_ms},
      {"side_tolerance_ms", c.side_tolerance_ms},
      {"contact_max_age_ms", c.contact_max_age_ms},
      {"arrival_wait_ms", c.arrival_wait_ms},
      {"buffer_span_s", c.buffer_span_s},
      {"max_stamp_lead_ms", c.max_stamp_lead_ms},
      {"queue_size", c.queue_size},
      {"writer_threads", c.writer_threads},
      {"png_encoder", c.png_encoder},
      {"png_effort", c.png_effort},
      {"adaptive_png_effort", c.adaptive_png_effort},
      {"png_compression", c.png_compression},
      {"hdf5", c.hdf5},
      {"write", c.write},
      {"publish_synced", c.publish_synced},
      {"synced_queue_size", c.synced_queue_size},
  };
  json png = {{"encoder", c.png_encoder}};
  if (png_effort_) {
    const PngEffortControl::Stats effort = png_effort_->stats();
    png["effort_lowered"] = effort.lowered;
    png["effort_raised"] = effort.raised;
    png["packets_at_effort"] = {{"0", effort.written_at_effort[0]},
                                {"1", effort.written_at_effort[1]},
                                {"2", effort.written_at_effort[2]}};
  }
  json versions = {{"surgsync", SURGSYNC_VERSION},
                   {"roscpp", std::to_string(ROS_VERSION_MAJOR) + "." +
                                  std::to_string(ROS_VERSION_MINOR) + "." +
                                  std::to_string(ROS_VERSION_PATCH)},
                   {"opencv", CV_VERSION},
                   {"libdeflate", LIBDEFLATE_VERSION_STRING},
                   {"hdf5", H5_VERS_INFO}};
  std::lock_guard<std::mutex> policy_lock(policy_mutex_);
  const SyncStats& stats = policy_->stats();
  json streams = json::array();
  json match_drops = json::object();
  json optional_absent = json::object();
  json zero_stamps = json::object();
  json duplicate_stamps = json::object();
  json out_of_order = json::object();
  json stamp_jumps = json::object();
  json stamped_ahead = json::object();
  for (const StreamSpec& spec : streams_) {
    const SyncStreamStats& st = stats.streams[spec.index];
    json misses = json::object();
    for (int cause = 0; cause < kMissCauseCount; ++cause) {
      misses[missCauseName(static_cast<MissCause>(cause))] = st.misses[cause];
    }
    if (st.misses_total() > 0) {
      (policy_->options(spec.index).required ? match_drops : optional_absent)[spec.id] = misses;
    }
    if (st.zero_stamps > 0) zero_stamps[spec.id] = st.zero_stamps;
    if (st.duplicate_stamps > 0) duplicate_stamps[spec.id] = st.duplicate_stamps;
    if (st.out_of_order > 0) out_of_order[spec.id] = st.out_of_order;
    if (st.stamp_jumps > 0) stamp_jumps[spec.id] = st.stamp_jumps;
    if (st.ahead > 0) stamped_ahead[spec.id] = st.ahead;
    streams.push_back({{"id", spec.id},
                       {"topic", spec.topic},
                       {"required", policy_->options(spec.index).required},
                       {"messages", subscribers_->messageCount(spec.index)},
                       {"rejected", subscribers_->rejectedCount(spec.index)},
                       {"zero_stamps", st.zero_stamps},
                       {"duplicate_stamps", st.duplicate_stamps},
                       {"out_of_order", st.out_of_order},
                       {"stamp_jumps", st.stamp_jumps},
                       {"stamped_ahead", st.ahead},
                       {"evicted_unused", st.evicted}});
  }
  std::vector<int64_t> reference_stamps;
  for (const FrameStamps& f : frames) reference_stamps.push_back(f.reference_ns);
  std::lock_guard<std::mutex> results_lock(results_mutex_);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_wall_).count();
  return {
      {"recorder", recorderVersion()},
      {"versions", versions},
      {"settings", settings},
      {"clip", clip_ ? json(clip_->clipDir()) : json(nullptr)},
      {"started_ns", started_ns_},
      {"cutoff_ns", cutoff_ns},
      {"wall_time_s", wall_s},
      {"stop_reason", stop_reason},
      {"cut_short", cut_short},
      {"contact_sensors", c.common.streams.contact_arms},
      {"streams", streams},
      {"references_received", stats.references},
      {"packets_admitted", stats.admitted},
      {"packets_written", frames.size()},
      {"queued_at_stop", queued_at_stop_},
      {"frames", frames.size()},
      {"bytes_written", bytes_written_},
      {"disk_mb_per_s", wall_s > 0 ? static_cast<double>(bytes_written_) / 1e6 / wall_s : 0.0},
      {"camera_latency_ms", recorder::cameraLatencyJson(c.common.camera_latency)},
      {"png", png},
      {"synced", synced_ ? synced_->report() : json(nullptr)},
      {"non_finite_values_written_as_0", non_finite_values_},
      {"drops",
       {{"match_total", stats.dropped},
        {"match_by_stream", match_drops},
        {"queue_overflow", queue_->droppedCount()},
        {"write_failed", write_failures_},
        {"reference_out_of_order", stats.out_of_order_references},
        {"reference_after_cutoff", stats.after_cutoff},
        {"reference_before_stream_start", stats.before_start},
        {"reference_evicted", stats.streams[0].evicted},
        {"zero_stamps", zero_stamps},
        {"duplicate_stamps", duplicate_stamps},
        {"stamp_jumps", stamp_jumps}}},
      {"out_of_order_samples", out_of_order},
      {"stamped_ahead_samples", stamped_ahead},
      {"optional_absent", optional_absent},
      {"rate_hz", summaryJson(ratePerSecond(reference_stamps))},
      {"latency_ms", latencyReport(streams_, frames)},
  };
}

}  // namespace online
}  // namespace surgsync
