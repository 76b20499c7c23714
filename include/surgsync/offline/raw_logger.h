// The offline raw logger node: every frame of every camera into one video per camera (encoded off
// the callback threads), every kinematic/contact sample into one binary log per topic, plus the
// meta files of docs/raw_log_format.md. Parameters: config/recorder.yaml (shared) and
// config/raw_logger.yaml.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <ros/ros.h>

#include "surgsync/offline/camera_recorder.h"
#include "surgsync/offline/kinematic_stream_log.h"
#include "surgsync/recorder/recorder_config.h"
#include "surgsync/recorder/recording.h"
#include "surgsync/recorder/subscriber_set.h"

namespace surgsync {
namespace offline {

struct RawLoggerOptions {
  VideoEncoderOptions encoder;   // codec, jpeg_quality
  int queue_size = 30;           // frames per camera waiting for the encoder
  double flush_period_ms = 100;  // kinematic logs reach the kernel at least this often
  double container_fps = 60.0;   // ffv1 container header only; stamps come from the timetable
  double status_period_s = 5.0;  // a status line this often while recording (0: never)
};

// Reads the raw logger's own parameters (config/raw_logger.yaml; *options holds the defaults on
// entry) and validates them; false with a one-line reason naming the parameter.
bool readRawLoggerOptions(recorder::ParamReader& params, RawLoggerOptions* options, std::string* error);

// A kinematic stream's log inside the raw log: "kin/<file stem>.bin".
std::string kinematicLogFile(const recorder::StreamSpec& spec);

// One stream's entry of meta/streams.json (without the camera latency, which comes from the
// config): also printed by the stream_table tool, so bag_to_raw.py writes the logger's manifest.
nlohmann::json streamManifestEntry(const recorder::StreamSpec& spec, const std::string& codec);

// Driven by recorder::runRecording() (node: nodes/raw_logger.cpp, nodelet:
// src/nodelets/raw_logger_nodelet.cpp); needs a running spinner.
class RawLogger : public recorder::Recording {
 public:
  RawLogger(ros::NodeHandle nh, ros::NodeHandle private_nh);
  ~RawLogger() override;

  // Reads and validates every parameter; false after one ROS_FATAL line naming the problem.
  bool configure();
  // Creates <data_root>/offline_raw/<n>/, writes the start files and subscribes.
  bool start() override;
  double durationS() const override { return config_.duration_s; }
  // One status line per status_period_s.
  void logStatus() override;
  // After a write error of any file (disk full): "disk full: <error>" (or "write failed: <error>"),
  // so that runRecording stops the recording; empty while none.
  std::string failure() override;
  // stop(); every file is closed and the report written. False when a write error (disk full) cut
  // the recording short (the process then exits 1).
  bool finish(const std::string& stop_reason) override;
  const RawLoggerOptions& options() const { return options_; }
  const recorder::RecorderConfig& config() const { return config_; }
  // Unsubscribes, drains the encoders, closes every file, writes the end files and the report.
  // Returns the report (also written to meta/recording_report.json and printed). After a write
  // error the report's stop_reason is "disk full: <error>" (or "write failed: <error>"),
  // cut_short is true and end_times.json is not written.
  nlohmann::json stop(const std::string& reason);

 private:
  struct CameraStream;
  // start()'s parts: one video pipeline or kinematic log per stream (and the start files), then
  // the subscriptions and the flush timer.
  bool openStreamFiles(int64_t flush_period_ns);
  void subscribe(int64_t flush_period_ns);
  void onKinematic(const recorder::StreamSpec& spec, recorder::KinematicSample&& sample);
  void onContact(const recorder::StreamSpec& spec, recorder::ContactSample&& sample);
  void onImage(const recorder::StreamSpec& spec, recorder::ImageFrame&& frame);
  void onCameraInfo(const recorder::StreamSpec& spec, const recorder::CameraCalibration& calibration);
  // Write errors (disk full) of any file: the first is kept; failure() then stops the recording.
  void noteWriteFailure(const std::string& error);
  std::string firstWriteFailure();
  void writeCameraInfoFiles();
  void writeCalibrationFolder();
  void writeStartFiles();
  void writeEndFiles();
  nlohmann::json buildReport(const std::string& reason) const;
  std::string metaPath(const std::string& name) const;
  void writeJson(const std::string& path, const nlohmann::json& content) const;

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  recorder::RecorderConfig config_;
  RawLoggerOptions options_;
  std::string raw_dir_;
  std::vector<recorder::StreamSpec> streams_;
  std::map<int, std::unique_ptr<KinematicStreamLog>> kinematic_logs_;  // by stream index
  std::map<int, std::unique_ptr<CameraRecorder>> camera_recorders_;    // by stream index
  std::unique_ptr<recorder::SubscriberSet> subscribers_;
  ros::WallTimer flush_timer_;
  mutable std::mutex calibration_mutex_;
  std::map<std::string, recorder::CameraCalibration> camera_infos_;  // by camera name
  int64_t start_ns_ = 0;
  int64_t start_wall_ns_ = 0;
  int64_t last_status_wall_ns_ = 0;
  bool stopped_ = false;
  std::mutex failure_mutex_;
  std::string write_failure_;
  bool failure_reported_ = false;
};

// Any ROS parameter tree as JSON (for meta/config.json).
nlohmann::json xmlRpcToJson(XmlRpc::XmlRpcValue& value);

}  // namespace offline
}  // namespace surgsync
