// What the two translation units of OnlineRecorder share (online_recorder.cpp: configuration,
// callbacks, matching and writing; online_recorder_finish.cpp: the end of a recording). Private to
// src/online/.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include <ros/time.h>

#include "surgsync/recorder/conversions.h"

#ifndef SURGSYNC_VERSION
#define SURGSYNC_VERSION "unknown"
#endif

namespace surgsync {
namespace online {
namespace detail {

constexpr char kReportFile[] = "recording_report.json";
constexpr std::chrono::milliseconds kSyncPeriod(2);  // the sync loop's deadline tick

inline int64_t nowNs() { return recorder::rosTimeToNs(ros::Time::now()); }

inline std::string recorderVersion() {
  return std::string("surgsync ") + SURGSYNC_VERSION + " online_recorder";
}

}  // namespace detail
}  // namespace online
}  // namespace surgsync
