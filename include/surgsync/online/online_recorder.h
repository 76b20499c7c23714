// The online-matching recorder (the SurgSync paper's Algorithm 1): subscribes to every configured
// stream, matches each left image with the nearest sample of every other stream
// (NearestSyncPolicy), queues admitted packets (PacketQueue, never blocking a callback) and writes
// them with a pool of writer threads into an online raw clip (ClipWriter). On stop it finishes
// matching up to the cut-off stamp, drains the queue, finalizes the clip and writes
// recording_report.json at the clip root.
//
// Threads: ROS spinner threads (callbacks: convert + add to the policy), one sync thread
// (decides references every 2 ms), `writer_threads` writers, and the thread of
// recorder::runRecording() (status and stop sequence; the node's main thread or the nodelet's).
#pragma once

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <ros/ros.h>

#include "surgsync/online/clip_writer.h"
#include "surgsync/online/nearest_sync_policy.h"
#include "surgsync/online/online_config.h"
#include "surgsync/online/packet.h"
#include "surgsync/online/packet_queue.h"
#include "surgsync/online/png_effort_control.h"
#include "surgsync/online/recording_report.h"
#include "surgsync/online/synced_publisher.h"
#include "surgsync/recorder/recording.h"
#include "surgsync/recorder/subscriber_set.h"

namespace surgsync {
namespace online {

// Driven by recorder::runRecording() (node: nodes/online_recorder.cpp, nodelet:
// src/nodelets/online_recorder_nodelet.cpp); needs a running spinner.
class OnlineRecorder : public recorder::Recording {
 public:
  OnlineRecorder(ros::NodeHandle nh, ros::NodeHandle private_nh);
  ~OnlineRecorder() override;

  // Reads and validates every parameter; a bad one is one ROS_FATAL line and false. Creates
  // nothing.
  bool configure();
  // Creates the clip and subscribes.
  bool start() override;
  double durationS() const override { return config_.common.duration_s; }
  // One status line per ~status_period.
  void logStatus() override;
  // "disk full: <error>" once a write failed for lack of space (the recording must stop).
  std::string failure() override;
  // Finishes matching up to the cut-off, drains the queue, finalizes the clip and the report.
  // False when the clip could not be finalized or was cut short by a full disk (it keeps its
  // in-progress marker; the complete frames are kept).
  bool finish(const std::string& stop_reason) override;

 private:
  using Policy = NearestSyncPolicy<recorder::Sample>;

  void onSample(const recorder::StreamSpec& spec, recorder::Sample&& sample);
  void onCameraInfo(const recorder::StreamSpec& spec, const recorder::CameraCalibration& info);
  void syncLoop();
  void emit(std::vector<Policy::Match>&& matches, int64_t decided_after_ns);
  void writerLoop();
  void printStatus(double elapsed_s);
  bool createClip(std::string* error);
  bool finishWithoutClip(const std::string& reason, int64_t cutoff_ns);
  bool copyConfiguredCalibration(std::string* error);
  // camera_calibration/ from the latest camera_info: each file rewritten only when its content
  // changed. Not `final`: nothing is written until both stereo camera_info have arrived (so a
  // killed clip keeps its calibration); `final`: a missing camera_info is an error.
  bool writeCalibrationFromCameraInfo(bool final, std::string* error);
  nlohmann::json buildReport(const std::string& stop_reason, bool cut_short, int64_t cutoff_ns,
                             const std::vector<FrameStamps>& frames) const;

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  OnlineRecorderConfig config_;
  std::vector<recorder::StreamSpec> streams_;
  std::unique_ptr<recorder::SubscriberSet> subscribers_;
  std::unique_ptr<ClipWriter> clip_;
  std::unique_ptr<PacketQueue<Packet>> queue_;
  std::unique_ptr<PngEffortControl> png_effort_;  // fast encoder only

  mutable std::mutex policy_mutex_;
  std::unique_ptr<Policy> policy_;
  int64_t latest_receive_ns_ = 0;  // newest receive time handed to the policy (its clock)
  std::map<std::string, size_t> measured_js_stream_;  // arm -> stream index of its measured_js
  std::map<std::string, double> measured_frequency_hz_;  // sync thread only

  std::unique_ptr<SyncedPublisher> synced_;  // ~publish_synced
  std::mutex sync_wake_mutex_;
  std::condition_variable sync_wake_;
  bool sample_arrived_ = false;  // under sync_wake_mutex_

  std::atomic<bool> sync_running_{false};
  std::thread sync_thread_;
  std::vector<std::thread> writers_;
  uint64_t next_seq_ = 0;  // sync thread only (and the stop sequence after it has joined)
  size_t queued_at_stop_ = 0;  // packets still waiting for the writers when input stopped

  mutable std::mutex results_mutex_;
  std::map<uint64_t, FrameStamps> written_;  // seq -> stamps of each complete frame
  uint64_t write_failures_ = 0;
  std::string disk_full_;  // the first out-of-space write error; later packets are not tried
  uint64_t bytes_written_ = 0;
  uint64_t non_finite_values_ = 0;
  double worst_latency_ms_ = 0.0;  // since the last status line
  std::string worst_latency_stream_;
  uint64_t written_at_last_status_ = 0;

  mutable std::mutex calibration_mutex_;
  std::map<int, recorder::CameraCalibration> camera_info_;  // stream index -> latest
  std::map<int, cv::Size> image_size_;                      // stream index -> first frame size
  std::map<std::string, std::string> calibration_written_;  // clip-relative path -> content

  int64_t started_ns_ = 0;
  std::chrono::steady_clock::time_point started_wall_;
  std::chrono::steady_clock::time_point last_status_;
};

}  // namespace online
}  // namespace surgsync
