// The lifecycle both recorders share, in one place for the node and the nodelet form:
// start -> record until StopControl says stop (status lines meanwhile) -> finish (stop input,
// drain, finalize). The node runs it on its main thread (runRecordingNode); a nodelet runs it on
// a thread of its own (RecordingThread), whose destructor stops and finalizes exactly as Ctrl-C
// does for the node.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include <ros/ros.h>

#include "surgsync/recorder/param_reader.h"
#include "surgsync/recorder/stop_control.h"

namespace surgsync {
namespace recorder {

// What a recorder implements to be driven by runRecording().
class Recording {
 public:
  virtual ~Recording() = default;
  // Creates the output and subscribes; false after one ROS_FATAL line.
  virtual bool start() = 0;
  // ~duration (0: until stopped).
  virtual double durationS() const = 0;
  // Called about every 100 ms while recording; prints a status line when one is due.
  virtual void logStatus() = 0;
  // Non-empty when the recording cannot go on (e.g. "disk full: <error>"): runRecording() then
  // stops it with this as the stop reason. Polled with logStatus().
  virtual std::string failure() { return std::string(); }
  // Stops the input, writes everything admitted, finalizes; false when the output could not be
  // finalized.
  virtual bool finish(const std::string& stop_reason) = 0;
};

// start, record until `stop` is requested (or the recording reports a failure), finish. Returns
// the exit code: 0, or 1 when the recording did not start, was not finalized or was cut short.
// Needs a running spinner.
int runRecording(Recording& recording, StopControl& stop);

// A recorder's process: its own signals and `q` key, 2 spinner threads (image conversion and the
// 1 kHz kinematics side by side), runRecording. Call after a successful configure().
int runRecordingNode(Recording& recording, ros::NodeHandle private_nh);

// ~nodelet_exit_when_done (nodelets only; default true): see RecordingThread.
bool readNodeletExitWhenDone(ParamReader& params);

// A recording inside another process (nodelet): runRecording on its own thread, `~stop` and
// `~duration` as for the node, no signal handlers. Destroying it stops and finalizes the recording
// (nodelet unloaded, manager shut down) before returning. A recording that ends by itself (~stop,
// ~duration) shuts the process down, as the node's exit ends a launch where it is required,
// unless ~nodelet_exit_when_done is false (the manager's other nodelets, cameras, keep running).
class RecordingThread {
 public:
  RecordingThread(Recording& recording, ros::NodeHandle private_nh);
  ~RecordingThread();
  RecordingThread(const RecordingThread&) = delete;
  RecordingThread& operator=(const RecordingThread&) = delete;

 private:
  StopControl stop_;
  bool exit_when_done_ = true;
  std::atomic<bool> unloading_{false};
  std::thread thread_;
};

}  // namespace recorder
}  // namespace surgsync
