// The one set of time units of the C++ code (recorders, simulator, tools): every stamp and duration
// in logic is int64 nanoseconds, and these are the only conversions between units. No ROS; the
// ros::Time conversion is surgsync/ros_time.h, the raw clip's {"sec", "nsec"} stamp
// surgsync/stamp_json.h.
#pragma once

#include <cstdint>

namespace surgsync {

constexpr int64_t kNsPerMs = 1000000;
constexpr int64_t kNsPerSec = 1000000000;

// Rounded to the nearest ns, halves away from zero (as std::llround; constexpr, unlike it).
constexpr int64_t roundToNs(double ns) { return static_cast<int64_t>(ns + (ns >= 0 ? 0.5 : -0.5)); }
constexpr int64_t secToNs(double s) { return roundToNs(s * kNsPerSec); }
constexpr int64_t msToNs(double ms) { return roundToNs(ms * kNsPerMs); }
constexpr double nsToSec(int64_t ns) { return static_cast<double>(ns) / kNsPerSec; }
constexpr double nsToMs(int64_t ns) { return static_cast<double>(ns) / kNsPerMs; }

// A stamp as the raw clip format writes it ({"sec", "nsec"}), nsec in [0, 1e9).
struct SecNsec {
  int64_t sec = 0;
  int64_t nsec = 0;
};

constexpr SecNsec splitNs(int64_t ns) {
  SecNsec out;
  out.sec = ns / kNsPerSec;
  out.nsec = ns % kNsPerSec;
  if (out.nsec < 0) {  // floor division for stamps before the epoch
    out.nsec += kNsPerSec;
    out.sec -= 1;
  }
  return out;
}

constexpr int64_t joinSecNsec(int64_t sec, int64_t nsec) { return sec * kNsPerSec + nsec; }

}  // namespace surgsync
