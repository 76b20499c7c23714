// One place that decides when a recording stops: `q` on the terminal (only when stdin is a tty),
// SIGINT / SIGTERM, the `~stop` service (std_srvs/Trigger), the `~duration` limit, or ROS shutdown.
// Call ros::init with ros::init_options::NoSigintHandler so that Ctrl-C reaches this class
// instead of shutting roscpp down before the recording is finalized. In a nodelet the process
// (its signals and terminal) belongs to the nodelet manager: ProcessControls::kNone leaves them
// alone, and the manager's shutdown is seen as "ROS shutdown".
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

#include <ros/ros.h>
#include <std_srvs/Trigger.h>

namespace surgsync {
namespace recorder {

// Whether the recorder owns its process: SIGINT/SIGTERM handlers and the `q` key reader.
enum class ProcessControls { kOwn, kNone };

class StopControl {
 public:
  // Advertises `~stop` on `private_nh`; with kOwn also installs the SIGINT/SIGTERM handlers.
  explicit StopControl(ros::NodeHandle private_nh, ProcessControls controls = ProcessControls::kOwn);
  ~StopControl();  // restores the terminal and the signal handlers

  // Starts the duration clock (0: no limit) and, with kOwn and stdin a terminal, the `q` key
  // reader.
  void start(double duration_s);
  void request(const std::string& reason);
  bool requested();
  // Why it stopped ("SIGINT", "~stop service", "q key", "duration 10 s", "ROS shutdown").
  std::string reason();
  // Sleeps until a stop is requested or `timeout_s` passes; returns requested().
  bool waitFor(double timeout_s);

 private:
  bool onStopService(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  void readKeys();

  ros::NodeHandle private_nh_;
  ProcessControls controls_;
  ros::ServiceServer stop_service_;
  std::mutex mutex_;
  std::string reason_;
  std::atomic<bool> requested_{false};
  std::atomic<bool> key_reader_running_{false};
  std::thread key_reader_;
  bool terminal_modified_ = false;
  bool has_deadline_ = false;
  std::chrono::steady_clock::time_point deadline_;
  double duration_s_ = 0.0;
};

}  // namespace recorder
}  // namespace surgsync
