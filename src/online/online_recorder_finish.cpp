#include "surgsync/online/online_recorder.h"

#include <libdeflate.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/core/version.hpp>
#include <ros/common.h>

#include "online_recorder_internal.h"
#include "surgsync/online/latency_stats.h"
#include "surgsync/recorder/calibration_io.h"
#include "surgsync/recorder/conversions.h"
#include "surgsync/recorder/file_io.h"
#include "surgsync/recorder/meta_data.h"
#include "surgsync/recorder/time_units.h"

// The end of a recording: drain and finalize the clip, its calibration and its report.

namespace fs = std::filesystem;

namespace surgsync {
namespace online {

using detail::kReportFile;
using detail::kSyncPeriod;
using detail::nowNs;
using detail::recorderVersion;
using recorder::SampleKind;
using recorder::StreamSpec;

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
  // A summary of no samples has null figures (latencySummaryJson): logged as nan.
  const auto figure = [&all](const char* key) {
    return all[key].is_number() ? all[key].get<double>() : NAN;
  };
  ROS_INFO("online_recorder: %s: %zu frames, %.2f +- %.2f Hz, latency %.2f +- %.2f ms "
           "(median %.2f, p99 %.2f, max %.2f); report: %s/%s",
           cut_short ? "clip CUT SHORT (disk full; marked unfinished)"
                     : ok ? "clip finished" : "clip NOT finalized",
           frames.size(),
           report["rate_hz"]["mean"].get<double>(), report["rate_hz"]["std"].get<double>(),
           figure("mean_ms"), figure("std_ms"), figure("median_ms"), figure("p99_ms"), figure("max_ms"),
           clip_->clipDir().c_str(), kReportFile);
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

namespace {

// The settings that shaped the clip, as read (report "settings").
nlohmann::json settingsJson(const OnlineRecorderConfig& c) {
  return {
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
      {"write", c.write},
      {"publish_synced", c.publish_synced},
      {"synced_queue_size", c.synced_queue_size},
  };
}

nlohmann::json versionsJson() {
  return {{"surgsync", SURGSYNC_VERSION},
          {"roscpp", std::to_string(ROS_VERSION_MAJOR) + "." + std::to_string(ROS_VERSION_MINOR) + "." +
                         std::to_string(ROS_VERSION_PATCH)},
          {"opencv", CV_VERSION},
          {"libdeflate", LIBDEFLATE_VERSION_STRING}};
}

nlohmann::json pngJson(const std::string& encoder, const PngEffortControl* effort_control) {
  nlohmann::json png = {{"encoder", encoder}};
  if (effort_control) {
    const PngEffortControl::Stats effort = effort_control->stats();
    png["effort_lowered"] = effort.lowered;
    png["effort_raised"] = effort.raised;
    png["packets_at_effort"] = {{"0", effort.written_at_effort[0]},
                                {"1", effort.written_at_effort[1]},
                                {"2", effort.written_at_effort[2]}};
  }
  return png;
}

// The per-stream part of the report: one entry per stream, and per counter the streams where it
// is not 0.
struct StreamsReport {
  nlohmann::json streams = nlohmann::json::array();
  nlohmann::json match_drops = nlohmann::json::object();
  nlohmann::json optional_absent = nlohmann::json::object();
  nlohmann::json zero_stamps = nlohmann::json::object();
  nlohmann::json duplicate_stamps = nlohmann::json::object();
  nlohmann::json out_of_order = nlohmann::json::object();
  nlohmann::json stamp_jumps = nlohmann::json::object();
  nlohmann::json stamped_ahead = nlohmann::json::object();
};

template <typename Policy>
StreamsReport streamsReport(const std::vector<StreamSpec>& specs, const SyncStats& stats, const Policy& policy,
                            const recorder::SubscriberSet& subscribers) {
  using nlohmann::json;
  StreamsReport r;
  for (const StreamSpec& spec : specs) {
    const SyncStreamStats& st = stats.streams[spec.index];
    json misses = json::object();
    for (int cause = 0; cause < kMissCauseCount; ++cause) {
      misses[missCauseName(static_cast<MissCause>(cause))] = st.misses[cause];
    }
    const bool required = policy.options(spec.index).required;
    if (st.misses_total() > 0) (required ? r.match_drops : r.optional_absent)[spec.id] = misses;
    if (st.zero_stamps > 0) r.zero_stamps[spec.id] = st.zero_stamps;
    if (st.duplicate_stamps > 0) r.duplicate_stamps[spec.id] = st.duplicate_stamps;
    if (st.out_of_order > 0) r.out_of_order[spec.id] = st.out_of_order;
    if (st.stamp_jumps > 0) r.stamp_jumps[spec.id] = st.stamp_jumps;
    if (st.ahead > 0) r.stamped_ahead[spec.id] = st.ahead;
    r.streams.push_back({{"id", spec.id},
                         {"topic", spec.topic},
                         {"required", required},
                         {"messages", subscribers.messageCount(spec.index)},
                         {"rejected", subscribers.rejectedCount(spec.index)},
                         {"zero_stamps", st.zero_stamps},
                         {"duplicate_stamps", st.duplicate_stamps},
                         {"out_of_order", st.out_of_order},
                         {"stamp_jumps", st.stamp_jumps},
                         {"stamped_ahead", st.ahead},
                         {"evicted_unused", st.evicted}});
  }
  return r;
}

}  // namespace

nlohmann::json OnlineRecorder::buildReport(const std::string& stop_reason, bool cut_short,
                                           int64_t cutoff_ns,
                                           const std::vector<FrameStamps>& frames) const {
  using nlohmann::json;
  const OnlineRecorderConfig& c = config_;
  const json png = pngJson(c.png_encoder, png_effort_.get());  // before the locks, as it always was
  std::lock_guard<std::mutex> policy_lock(policy_mutex_);
  const SyncStats& stats = policy_->stats();
  const StreamsReport per_stream = streamsReport(streams_, stats, *policy_, *subscribers_);
  std::vector<int64_t> reference_stamps;
  for (const FrameStamps& f : frames) reference_stamps.push_back(f.reference_ns);
  std::lock_guard<std::mutex> results_lock(results_mutex_);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_wall_).count();
  return {
      {"recorder", recorderVersion()},
      {"versions", versionsJson()},
      {"settings", settingsJson(c)},
      {"clip", clip_ ? json(clip_->clipDir()) : json(nullptr)},
      {"started_ns", started_ns_},
      {"cutoff_ns", cutoff_ns},
      {"wall_time_s", wall_s},
      {"stop_reason", stop_reason},
      {"cut_short", cut_short},
      {"contact_sensors", c.common.streams.contact_arms},
      {"streams", per_stream.streams},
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
        {"match_by_stream", per_stream.match_drops},
        {"queue_overflow", queue_->droppedCount()},
        {"write_failed", write_failures_},
        {"reference_out_of_order", stats.out_of_order_references},
        {"reference_after_cutoff", stats.after_cutoff},
        {"reference_before_stream_start", stats.before_start},
        {"reference_evicted", stats.streams[0].evicted},
        {"zero_stamps", per_stream.zero_stamps},
        {"duplicate_stamps", per_stream.duplicate_stamps},
        {"stamp_jumps", per_stream.stamp_jumps}}},
      {"out_of_order_samples", per_stream.out_of_order},
      {"stamped_ahead_samples", per_stream.stamped_ahead},
      {"optional_absent", per_stream.optional_absent},
      {"rate_hz", summaryJson(ratePerSecond(reference_stamps))},
      {"latency_ms", latencyReport(streams_, frames)},
  };
}

}  // namespace online
}  // namespace surgsync
