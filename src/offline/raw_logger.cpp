#include "surgsync/offline/raw_logger.h"

#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "surgsync/offline/json_lines_writer.h"
#include "surgsync/offline/posix_file.h"
#include "surgsync/recorder/calibration_io.h"
#include "surgsync/recorder/conversions.h"
#include "surgsync/recorder/file_io.h"
#include "surgsync/recorder/meta_data.h"
#include "surgsync/recorder/time_units.h"
#include "surgsync/stamp_json.h"

namespace surgsync {
namespace offline {

using recorder::SampleKind;
using recorder::StreamSpec;

namespace {

constexpr const char* kRawDataset = "offline_raw";

int64_t wallNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int64_t rosNowNs() { return recorder::rosTimeToNs(ros::Time::now()); }

// Rate from the span of stamps: (n - 1) intervals over last - first.
double rateHz(uint64_t count, int64_t first_ns, int64_t last_ns) {
  if (count < 2 || last_ns <= first_ns) return 0.0;
  return static_cast<double>(count - 1) / recorder::nsToSec(last_ns - first_ns);
}

double cpuSeconds() {
  struct rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

bool makeDir(const std::string& path) { return ::mkdir(path.c_str(), 0755) == 0 || errno == EEXIST; }

}  // namespace

RawLogger::RawLogger(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(std::move(nh)), private_nh_(std::move(private_nh)) {}

RawLogger::~RawLogger() {
  if (!stopped_ && !raw_dir_.empty()) stop("destructor");
}

bool RawLogger::configure() {
  std::string error;
  recorder::ParamReader params(private_nh_);
  if (!recorder::readRecorderConfig(params, &config_, &error) ||
      !readRawLoggerOptions(params, &options_, &error)) {
    ROS_FATAL("%s", error.c_str());
    return false;
  }
  // The defaults that matter are written back, so `rosparam get` and meta/config.json show them.
  private_nh_.setParam("codec", options_.encoder.codec);
  private_nh_.setParam("queue_size", options_.queue_size);
  private_nh_.setParam("flush_period_ms", options_.flush_period_ms);
  return true;
}

bool RawLogger::start() {
  std::string error;
  const std::string parent = config_.data_root + "/" + kRawDataset;
  if (!makeDir(config_.data_root) || !makeDir(parent)) {
    ROS_FATAL("cannot create %s: %s (set ~data_root to a writable folder)", parent.c_str(), std::strerror(errno));
    return false;
  }
  raw_dir_ = recorder::createNextIndexedDir(parent, &error);
  if (raw_dir_.empty()) {
    ROS_FATAL("%s", error.c_str());
    return false;
  }
  for (const char* folder : {"kin", "meta", "camera_info", "camera_calibration", "hand_eye_calibration"}) {
    makeDir(raw_dir_ + "/" + folder);
  }
  streams_ = recorder::buildStreams(config_.streams);
  const int64_t flush_period_ns = recorder::msToNs(options_.flush_period_ms);
  if (!openStreamFiles(flush_period_ns)) return false;
  if (!config_.hand_eye_dir.empty() &&
      recorder::copyFilesWithSuffix(config_.hand_eye_dir, raw_dir_ + "/hand_eye_calibration", ".json", &error) < 0) {
    ROS_ERROR("hand-eye files not copied: %s", error.c_str());
  }

  subscribe(flush_period_ns);
  last_status_wall_ns_ = wallNowNs();
  ROS_INFO("raw logger: recording %zu streams into %s (codec %s)", streams_.size(), raw_dir_.c_str(),
           options_.encoder.codec.c_str());
  const std::string uncalibrated = recorder::uncalibratedWarning(config_.camera_latency);
  if (!uncalibrated.empty()) ROS_WARN("raw logger: %s", uncalibrated.c_str());
  return true;
}

bool RawLogger::openStreamFiles(int64_t flush_period_ns) {
  try {
    for (const StreamSpec& spec : streams_) {
      if (spec.kind == SampleKind::kImage) {
        const VideoCodecInfo codec = *findVideoCodec(options_.encoder.codec);
        const std::string stem = spec.camera_row->raw_video_stem;
        CameraRecorderOptions camera;
        camera.camera = stem;
        camera.video_path = raw_dir_ + "/" + stem + codec.extension;
        camera.timetable_path = metaPath(stem + "_timetable.json");
        camera.dropped_path = metaPath(stem + "_dropped.json");
        camera.encoder = options_.encoder;
        camera.nominal_fps = options_.container_fps;
        camera.queue_capacity = static_cast<size_t>(options_.queue_size);
        const std::string topic = spec.topic;
        camera_recorders_[spec.index] = std::make_unique<CameraRecorder>(
            camera,
            [topic](const std::string&, FrameDropReason reason, int64_t stamp_ns, uint64_t dropped_so_far) {
              ROS_WARN_THROTTLE(1.0, "%s: frame stamped %.6f s dropped (%s); %llu dropped so far", topic.c_str(),
                                recorder::nsToSec(stamp_ns), frameDropReasonName(reason),
                                static_cast<unsigned long long>(dropped_so_far));
            },
            [this, topic](const std::string&, const std::string& message) {
              ROS_ERROR("%s: write failed, the camera's further frames are dropped: %s", topic.c_str(),
                        message.c_str());
              noteWriteFailure(message);
            });
      } else {
        kinematic_logs_[spec.index] = std::make_unique<KinematicStreamLog>(
            raw_dir_ + "/" + kinematicLogFile(spec), spec.topic, spec.kind, flush_period_ns);  // never kImage here
      }
    }
    writeStartFiles();
  } catch (const std::exception& exception) {
    ROS_FATAL("cannot set up the raw log in %s: %s", raw_dir_.c_str(), exception.what());
    return false;
  }
  return true;
}

void RawLogger::subscribe(int64_t flush_period_ns) {
  recorder::SubscriberCallbacks callbacks;
  callbacks.on_kinematic = [this](const StreamSpec& spec, recorder::KinematicSample&& sample) {
    onKinematic(spec, std::move(sample));
  };
  callbacks.on_contact = [this](const StreamSpec& spec, recorder::ContactSample&& sample) {
    onContact(spec, std::move(sample));
  };
  callbacks.on_image = [this](const StreamSpec& spec, recorder::ImageFrame&& frame) { onImage(spec, std::move(frame)); };
  callbacks.on_camera_info = [this](const StreamSpec& spec, const recorder::CameraCalibration& calibration) {
    onCameraInfo(spec, calibration);
  };
  // Half the flush period: a record waits at most one period before it reaches the kernel.
  flush_timer_ = nh_.createWallTimer(ros::WallDuration(recorder::nsToSec(flush_period_ns) / 2.0),
                                     [this](const ros::WallTimerEvent&) {
                                       for (auto& entry : kinematic_logs_) entry.second->flush();
                                     });
  // Subscriber queue as deep as the encoder queue: a stall of the callback threads (loaded
  // machine) must not drop frames before they reach the recorder.
  subscribers_ = std::make_unique<recorder::SubscriberSet>(nh_, streams_, callbacks,
                                                           static_cast<uint32_t>(options_.queue_size));
  subscribers_->start(config_.no_data_warning_s);
}

void RawLogger::onKinematic(const StreamSpec& spec, recorder::KinematicSample&& sample) {
  try {
    if (!kinematic_logs_.at(spec.index)->append(sample, wallNowNs())) {
      ROS_WARN_THROTTLE(5.0, "%s: message lengths differ from the log's first message (missing values are NaN)",
                        spec.topic.c_str());
    }
  } catch (const std::exception& exception) {
    ROS_ERROR_THROTTLE(5.0, "%s: sample not logged: %s", spec.topic.c_str(), exception.what());
  }
}

void RawLogger::onContact(const StreamSpec& spec, recorder::ContactSample&& sample) {
  try {
    kinematic_logs_.at(spec.index)->append(sample, wallNowNs());
  } catch (const std::exception& exception) {
    ROS_ERROR_THROTTLE(5.0, "%s: sample not logged: %s", spec.topic.c_str(), exception.what());
  }
}

void RawLogger::onImage(const StreamSpec& spec, recorder::ImageFrame&& frame) {
  camera_recorders_.at(spec.index)->push(std::move(frame));
}

void RawLogger::onCameraInfo(const StreamSpec& spec, const recorder::CameraCalibration& calibration) {
  bool first;
  {
    std::lock_guard<std::mutex> lock(calibration_mutex_);
    first = camera_infos_.count(spec.camera_row->name) == 0;
    camera_infos_[spec.camera_row->name] = calibration;
  }
  if (first) writeCameraInfoFiles();  // written at once: a crash keeps them
}

void RawLogger::writeCameraInfoFiles() {
  std::lock_guard<std::mutex> lock(calibration_mutex_);
  std::string error;
  const auto left = camera_infos_.find("left");
  for (const auto& entry : camera_infos_) {
    recorder::StereoExtrinsics extrinsics;  // identity/zeros unless it is the right camera
    if (entry.first == "right" && left != camera_infos_.end()) {
      extrinsics = recorder::stereoFromCameraInfo(left->second, entry.second);
    }
    const std::string path = raw_dir_ + "/camera_info/" + entry.first + ".yaml";
    if (!recorder::writeFileAtomic(path, recorder::cameraCalibrationYaml(entry.second, extrinsics), &error)) {
      ROS_ERROR("%s", error.c_str());
    }
  }
  const auto right = camera_infos_.find("right");
  if (left != camera_infos_.end() && right != camera_infos_.end()) {
    const std::string path = raw_dir_ + "/camera_info/stereo_calib_params.json";
    if (!recorder::writeFileAtomic(path, recorder::stereoCalibParams(left->second, right->second).dump(2), &error)) {
      ROS_ERROR("%s", error.c_str());
    }
  }
}

void RawLogger::writeCalibrationFolder() {
  std::string error;
  const std::string target = raw_dir_ + "/camera_calibration";
  const std::string source = config_.calibration_dir.empty() ? raw_dir_ + "/camera_info" : config_.calibration_dir;
  for (const char* suffix : {".yaml", ".json"}) {
    if (recorder::copyFilesWithSuffix(source, target, suffix, &error) < 0) {
      ROS_ERROR("calibration files not copied: %s", error.c_str());
    }
  }
}

std::string RawLogger::metaPath(const std::string& name) const { return raw_dir_ + "/meta/" + name; }

void RawLogger::writeJson(const std::string& path, const nlohmann::json& content) const {
  std::string error;
  if (!recorder::writeFileAtomic(path, content.dump(2) + "\n", &error)) ROS_ERROR("%s", error.c_str());
}

void RawLogger::writeStartFiles() {
  start_ns_ = rosNowNs();
  start_wall_ns_ = wallNowNs();
  nlohmann::json manifest = nlohmann::json::array();
  for (const StreamSpec& spec : streams_) {
    nlohmann::json entry = streamManifestEntry(spec, options_.encoder.codec);
    if (spec.kind == SampleKind::kImage) {
      // Raw stamps are kept; detached_match.py removes this latency (docs/raw_log_format.md).
      const auto latency = config_.camera_latency.find(spec.id);
      if (latency != config_.camera_latency.end()) {
        entry["latency_ms"] = latency->second.latency_ms;
        entry["latency_source"] = latency->second.source;
      }
    }
    manifest.push_back(entry);
  }
  writeJson(metaPath("streams.json"), {{"format_version", 1}, {"streams", manifest}});
  writeJson(metaPath("start_times.json"), {{"recording", stampJson(start_ns_)}});
  writeJson(metaPath("meta_data.json"), recorder::metaDataJson(config_.meta, "surgsync raw_logger"));
  XmlRpc::XmlRpcValue parameters;
  nlohmann::json config_json = nlohmann::json::object();
  if (private_nh_.getParam("", parameters)) config_json = xmlRpcToJson(parameters);
  config_json["resolved_data_root"] = config_.data_root;
  writeJson(metaPath("config.json"), config_json);
}

void RawLogger::writeEndFiles() {
  nlohmann::json starts = {{"recording", stampJson(start_ns_)}, {"streams", nlohmann::json::object()}};
  nlohmann::json ends = {{"recording", stampJson(rosNowNs())}, {"streams", nlohmann::json::object()}};
  for (const StreamSpec& spec : streams_) {
    int64_t first_ns = 0, last_ns = 0;
    if (spec.kind == SampleKind::kImage) {
      const CameraRecorderStats stats = camera_recorders_.at(spec.index)->stats();
      if (stats.frames_written == 0) continue;
      first_ns = stats.first_stamp_ns;
      last_ns = stats.last_stamp_ns;
    } else {
      const KinematicStreamStats stats = kinematic_logs_.at(spec.index)->stats();
      if (stats.samples == 0) continue;
      first_ns = stats.first_stamp_ns;
      last_ns = stats.last_stamp_ns;
    }
    starts["streams"][spec.id] = stampJson(first_ns);
    ends["streams"][spec.id] = stampJson(last_ns);
  }
  writeJson(metaPath("start_times.json"), starts);
  writeJson(metaPath("end_times.json"), ends);
}

void RawLogger::noteWriteFailure(const std::string& error) {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  if (write_failure_.empty()) write_failure_ = error;
}

std::string RawLogger::firstWriteFailure() {
  for (const auto& entry : kinematic_logs_) {
    const std::string error = entry.second->stats().write_error;
    if (!error.empty()) noteWriteFailure(error);
  }
  std::lock_guard<std::mutex> lock(failure_mutex_);
  return write_failure_;
}

std::string RawLogger::failure() {
  const std::string error = firstWriteFailure();
  if (error.empty()) return error;
  const std::string reason = writeFailureStopReason(error);
  if (!failure_reported_) {
    failure_reported_ = true;
    ROS_ERROR("%s: stopping the recording (what was flushed stays readable by detached_match)", reason.c_str());
  }
  return reason;
}

void RawLogger::logStatus() {
  if (options_.status_period_s <= 0.0) return;
  const int64_t now_ns = wallNowNs();
  if (now_ns - last_status_wall_ns_ < recorder::secToNs(options_.status_period_s)) return;
  last_status_wall_ns_ = now_ns;
  std::ostringstream line;
  line << "raw logger " << recorder::nsToSec(now_ns - start_wall_ns_) << " s:";
  for (const auto& entry : camera_recorders_) {
    const CameraRecorderStats stats = entry.second->stats();
    line << " " << entry.second->options().camera << " " << stats.frames_written << "/" << stats.frames_received
         << " frames (" << stats.frames_dropped << " dropped)";
  }
  uint64_t samples = 0;
  for (const auto& entry : kinematic_logs_) samples += entry.second->stats().samples;
  line << ", " << samples << " kinematic samples";
  ROS_INFO("%s", line.str().c_str());
}

nlohmann::json RawLogger::buildReport(const std::string& reason) const {
  const int64_t wall_ns = wallNowNs() - start_wall_ns_;
  nlohmann::json cameras = nlohmann::json::object();
  nlohmann::json topics = nlohmann::json::object();
  uint64_t total_bytes = 0;
  for (const StreamSpec& spec : streams_) {
    if (spec.kind == SampleKind::kImage) {
      const CameraRecorderStats stats = camera_recorders_.at(spec.index)->stats();
      total_bytes += stats.bytes_written;
      cameras[spec.camera_row->raw_video_stem] = {
          {"topic", spec.topic},
          {"frames_received", stats.frames_received},
          {"frames_written", stats.frames_written},
          {"frames_dropped", stats.frames_dropped},
          {"frames_missing_upstream", stats.frames_missing_upstream},
          {"bytes", stats.bytes_written},
          {"width", stats.width},
          {"height", stats.height},
          {"received_rate_hz", stats.frames_received / recorder::nsToSec(std::max<int64_t>(wall_ns, 1))},
          {"written_rate_hz", rateHz(stats.frames_written, stats.first_stamp_ns, stats.last_stamp_ns)},
          {"encode_ms_per_frame",
           stats.frames_written ? recorder::nsToMs(stats.encode_time_ns) / stats.frames_written : 0.0},
          {"max_queue_depth", stats.max_queue_depth},
          {"messages_rejected", subscribers_ ? subscribers_->rejectedCount(spec.index) : 0}};
    } else {
      const KinematicStreamStats stats = kinematic_logs_.at(spec.index)->stats();
      total_bytes += stats.bytes;
      topics[spec.id] = {{"topic", spec.topic},
                         {"file", kinematicLogFile(spec)},
                         {"samples", stats.samples},
                         {"bytes", stats.bytes},
                         {"rate_hz", rateHz(stats.samples, stats.first_stamp_ns, stats.last_stamp_ns)},
                         {"length_mismatches", stats.length_mismatches},
                         {"samples_lost", stats.samples_lost},
                         {"messages_rejected", subscribers_ ? subscribers_->rejectedCount(spec.index) : 0}};
    }
  }
  const double wall_s = recorder::nsToSec(wall_ns);
  return {{"raw_dir", raw_dir_},
          {"stop_reason", reason},
          {"codec", options_.encoder.codec},
          {"camera_latency_ms", recorder::cameraLatencyJson(config_.camera_latency)},
          {"wall_time_s", wall_s},
          {"cpu_time_s", cpuSeconds()},
          {"cpu_cores_used", wall_s > 0 ? cpuSeconds() / wall_s : 0.0},
          {"total_bytes", total_bytes},
          {"cameras", cameras},
          {"topics", topics},
          {"silent_topics", subscribers_ ? subscribers_->silentTopics() : std::vector<std::string>{}}};
}

bool RawLogger::finish(const std::string& stop_reason) {
  stop(stop_reason);
  return firstWriteFailure().empty();
}

nlohmann::json RawLogger::stop(const std::string& reason) {
  if (stopped_) return {};
  stopped_ = true;
  if (subscribers_) subscribers_->shutdown();
  flush_timer_.stop();
  for (auto& entry : camera_recorders_) {
    try {
      entry.second->stop();
    } catch (const std::exception& error) {  // the timetable's final form could not be written
      ROS_ERROR("%s", error.what());
      noteWriteFailure(error.what());
    }
  }
  for (auto& entry : kinematic_logs_) entry.second->close();
  writeCameraInfoFiles();
  writeCalibrationFolder();
  // A recording cut short by a write error says so: the stop reason names it, and no end_times.json
  // is written, so that detached_match treats the log as cut (as after a crash).
  const std::string failure = firstWriteFailure();
  const std::string effective_reason = failure.empty() ? reason : writeFailureStopReason(failure);
  if (failure.empty()) writeEndFiles();
  nlohmann::json report = buildReport(effective_reason);
  report["cut_short"] = !failure.empty();
  if (!failure.empty()) report["stop_requested_as"] = reason;
  writeJson(metaPath("recording_report.json"), report);

  std::ostringstream text;
  text << std::fixed << std::setprecision(2);
  text << "raw logger stopped (" << effective_reason << ") after " << report["wall_time_s"].get<double>() << " s: "
       << raw_dir_ << "\n";
  for (const auto& camera : report["cameras"].items()) {
    const auto& c = camera.value();
    text << "  " << camera.key() << ": " << c["frames_written"] << " of " << c["frames_received"]
         << " frames written, " << c["frames_dropped"] << " dropped here, ~" << c["frames_missing_upstream"]
         << " missing upstream (stamp gaps), " << c["written_rate_hz"].get<double>() << " Hz, " << c["bytes"]
         << " bytes, " << c["encode_ms_per_frame"].get<double>() << " ms/frame\n";
  }
  for (const auto& topic : report["topics"].items()) {
    const auto& t = topic.value();
    text << "  " << topic.key() << ": " << t["samples"] << " samples, " << t["rate_hz"].get<double>() << " Hz, "
         << t["bytes"] << " bytes\n";
  }
  text << "  total " << report["total_bytes"] << " bytes, CPU " << report["cpu_cores_used"].get<double>()
       << " cores; report: " << metaPath("recording_report.json");
  ROS_INFO("%s", text.str().c_str());
  for (const auto& camera : report["cameras"].items()) {
    const uint64_t missing = camera.value()["frames_missing_upstream"].get<uint64_t>();
    if (missing > 0) {
      ROS_WARN("%s: about %llu frames never reached the logger (gaps in the header stamps): the publisher, the "
               "network or this machine cannot move that many frames; lower the resolution or rate, or check "
               "the camera driver", camera.value()["topic"].get<std::string>().c_str(),
               static_cast<unsigned long long>(missing));
    }
  }
  return report;
}

}  // namespace offline
}  // namespace surgsync
