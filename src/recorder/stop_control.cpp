#include "surgsync/recorder/stop_control.h"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <sstream>

namespace surgsync {
namespace recorder {

namespace {

// Set by the signal handler (async-signal-safe); read by StopControl::requested().
volatile std::sig_atomic_t g_stop_signal = 0;

void onStopSignal(int signal_number) { g_stop_signal = signal_number; }

termios g_saved_terminal;

}  // namespace

StopControl::StopControl(ros::NodeHandle private_nh, ProcessControls controls)
    : private_nh_(private_nh), controls_(controls) {
  if (controls_ == ProcessControls::kOwn) {
    g_stop_signal = 0;
    std::signal(SIGINT, onStopSignal);
    std::signal(SIGTERM, onStopSignal);
  }
  stop_service_ = private_nh_.advertiseService("stop", &StopControl::onStopService, this);
}

StopControl::~StopControl() {
  key_reader_running_ = false;
  if (key_reader_.joinable()) key_reader_.join();
  if (terminal_modified_) tcsetattr(STDIN_FILENO, TCSANOW, &g_saved_terminal);
  if (controls_ == ProcessControls::kOwn) {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
}

void StopControl::start(double duration_s) {
  duration_s_ = duration_s;
  if (duration_s > 0.0) {
    has_deadline_ = true;
    deadline_ = std::chrono::steady_clock::now() +
                std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                    std::chrono::duration<double>(duration_s));
  }
  if (controls_ == ProcessControls::kOwn && isatty(STDIN_FILENO)) {
    // Single key presses without Enter; Ctrl-C still raises SIGINT (ISIG stays on).
    if (tcgetattr(STDIN_FILENO, &g_saved_terminal) == 0) {
      termios raw = g_saved_terminal;
      raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
      raw.c_cc[VMIN] = 1;
      raw.c_cc[VTIME] = 0;
      terminal_modified_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
    }
    key_reader_running_ = true;
    key_reader_ = std::thread(&StopControl::readKeys, this);
    ROS_INFO("recording: press q (or Ctrl-C) to stop");
  }
}

void StopControl::readKeys() {
  while (key_reader_running_ && !requested_) {
    pollfd fd{STDIN_FILENO, POLLIN, 0};
    if (poll(&fd, 1, 100) <= 0) continue;
    char key = 0;
    if (read(STDIN_FILENO, &key, 1) != 1) return;  // stdin closed
    if (key == 'q' || key == 'Q') request("q key");
  }
}

void StopControl::request(const std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (requested_) return;
  reason_ = reason;
  requested_ = true;
}

bool StopControl::requested() {
  if (requested_) return true;
  if (controls_ == ProcessControls::kOwn && g_stop_signal != 0) request(g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
  if (has_deadline_ && std::chrono::steady_clock::now() >= deadline_) {
    std::ostringstream reason;
    reason << "duration " << duration_s_ << " s";
    request(reason.str());
  }
  if (!ros::ok()) request("ROS shutdown");
  return requested_;
}

std::string StopControl::reason() {
  requested();
  std::lock_guard<std::mutex> lock(mutex_);
  return reason_;
}

bool StopControl::waitFor(double timeout_s) {
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(timeout_s));
  while (!requested() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return requested();
}

bool StopControl::onStopService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  request("~stop service");
  res.success = true;
  res.message = "stopping: finishing matching and writing";
  return true;
}

}  // namespace recorder
}  // namespace surgsync
