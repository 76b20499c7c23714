// A recorder (OnlineRecorder, RawLogger) as a nodelet: in the manager that also holds the camera
// nodelet (camera_sim, gscam), images arrive as shared pointers, with no serialization or copy.
// The lifecycle is the node's (recorder::runRecording), on a thread of its own: it ends on `~stop`,
// `~duration`, ROS shutdown, or when the nodelet is unloaded, and always finalizes the output.
#pragma once

#include <memory>

#include <nodelet/nodelet.h>
#include <ros/ros.h>

#include "surgsync/recorder/recording.h"

namespace surgsync {
namespace nodelets {

template <typename Recorder>
class RecorderNodelet : public nodelet::Nodelet {
 public:
  ~RecorderNodelet() override {
    recording_.reset();  // stop, drain and finalize while the recorder still exists
    recorder_.reset();
  }

 private:
  void onInit() override {
    // Multi-threaded handles: the manager's worker threads convert images and take the 1 kHz
    // kinematics side by side, as the node's 2 spinner threads do.
    recorder_ = std::make_unique<Recorder>(getMTNodeHandle(), getMTPrivateNodeHandle());
    if (!recorder_->configure()) {
      // As the node would exit: a recorder that records nothing must not look as if it ran.
      NODELET_FATAL("bad configuration (see above): shutting the nodelet manager down");
      ros::requestShutdown();
      return;
    }
    recording_ = std::make_unique<recorder::RecordingThread>(*recorder_, getMTPrivateNodeHandle());
  }

  std::unique_ptr<Recorder> recorder_;
  std::unique_ptr<recorder::RecordingThread> recording_;
};

}  // namespace nodelets
}  // namespace surgsync
