// Parameters of the online recorder: the shared recorder configuration plus matching, queue and
// writer settings. Defaults as in config/online_recorder.yaml.
#pragma once

#include <string>

#include <ros/node_handle.h>

#include "surgsync/recorder/recorder_config.h"

namespace surgsync {
namespace online {

struct OnlineRecorderConfig {
  recorder::RecorderConfig common;
  double tolerance_ms = 10.0;          // required streams: max |stamp - left image stamp|
  double side_tolerance_ms = 20.0;     // side camera (a 30 Hz camera is never nearer than 16.7 ms)
  double contact_max_age_ms = 500.0;   // held contact state: oldest usable (heartbeat 10 Hz)
  double arrival_wait_ms = 900.0;      // how long past stamp + tolerance a sample may be in transit
  double buffer_span_s = 1.0;          // per-stream buffer bound, in stamp time
  double max_stamp_lead_ms = 500.0;    // a stamp further ahead of its arrival is a clock jump
  int queue_size = 16;                 // packets waiting for the writers (1080p stereo: ~12 MB each)
  int writer_threads = 2;
  std::string png_encoder = "fast";    // fast | libdeflate | opencv
  int png_effort = 2;                  // fast encoder: 0 (stored) .. 2 (best filter per row)
  bool adaptive_png_effort = true;     // fast encoder: lower the effort while the queue fills
  int min_png_effort = 1;              // adaptive: never below (0 stored costs more kernel CPU)
  std::string jpeg_decode = "accurate";  // compressed cameras: accurate | fast (recorder/jpeg.h)
  int png_compression = 1;             // libdeflate / opencv: zlib level 0 (stored) .. 9
  std::string dataset = "online";      // clip folder under data_root; must start with "online"
  bool write = true;                   // false: match and publish on ~synced only, no clip
  bool publish_synced = true;          // publish every admitted packet on ~synced (SyncedFrame)
  int synced_queue_size = 4;           // packets waiting for the ~synced publisher thread
  int realtime_priority = 0;           // SCHED_FIFO priority of the matching and ~synced threads (0: normal)
  double status_period_s = 1.0;        // live status line on the console (0: none)
};

// Empty when valid, else one line naming the parameter and the fix (after the shared checks).
std::string validateOnlineConfig(const OnlineRecorderConfig& config);

// Reads every parameter (shared ones through readRecorderConfig) from `private_nh`.
bool readOnlineConfig(const ros::NodeHandle& private_nh, OnlineRecorderConfig* config,
                      std::string* error);
bool readOnlineConfig(recorder::ParamReader& params, OnlineRecorderConfig* config, std::string* error);

}  // namespace online
}  // namespace surgsync
