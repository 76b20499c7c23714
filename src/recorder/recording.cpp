#include "surgsync/recorder/recording.h"

namespace surgsync {
namespace recorder {

namespace {
constexpr double kStatusPollS = 0.1;
}  // namespace

int runRecording(Recording& recording, StopControl& stop) {
  if (!recording.start()) return 1;
  stop.start(recording.durationS());
  while (!stop.waitFor(kStatusPollS)) {
    recording.logStatus();
    const std::string failure = recording.failure();
    if (!failure.empty()) stop.request(failure);
  }
  return recording.finish(stop.reason()) ? 0 : 1;
}

bool readNodeletExitWhenDone(ParamReader& params) {
  bool exit_when_done = true;
  params.param("nodelet_exit_when_done", &exit_when_done);
  return exit_when_done;
}

int runRecordingNode(Recording& recording, ros::NodeHandle private_nh) {
  StopControl stop(private_nh, ProcessControls::kOwn);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int code = runRecording(recording, stop);
  spinner.stop();
  return code;
}

RecordingThread::RecordingThread(Recording& recording, ros::NodeHandle private_nh)
    : stop_(private_nh, ProcessControls::kNone) {
  ParamReader params(private_nh);
  exit_when_done_ = readNodeletExitWhenDone(params);
  thread_ = std::thread([this, &recording, name = private_nh.getNamespace()] {
    if (runRecording(recording, stop_) != 0) {
      ROS_ERROR("%s: the recording ended without a finalized output (see above)", name.c_str());
    }
    if (exit_when_done_ && !unloading_ && ros::ok()) {
      ROS_INFO("%s: recording ended (%s); shutting the process down", name.c_str(),
               stop_.reason().c_str());
      ros::requestShutdown();
    }
  });
}

RecordingThread::~RecordingThread() {
  unloading_ = true;
  // A manager shutting down unloads its nodelets after ros::ok() turned false: that is a ROS
  // shutdown, whichever of the recording's poll and this destructor sees it first. A no-op when
  // ~stop or ~duration came first.
  stop_.request(ros::ok() ? "nodelet unloaded" : "ROS shutdown");
  thread_.join();
}

}  // namespace recorder
}  // namespace surgsync
