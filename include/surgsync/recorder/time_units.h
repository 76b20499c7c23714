// Time units used by the recorders: every stamp in logic is int64 nanoseconds. These are the only
// conversions between units; ROS time conversions are in conversions.h.
#pragma once

#include <cmath>
#include <cstdint>

namespace surgsync {
namespace recorder {

constexpr int64_t kNsPerMs = 1000000;
constexpr int64_t kNsPerSec = 1000000000;

inline int64_t msToNs(double ms) { return static_cast<int64_t>(std::llround(ms * kNsPerMs)); }
inline int64_t secToNs(double s) { return static_cast<int64_t>(std::llround(s * kNsPerSec)); }
inline double nsToMs(int64_t ns) { return static_cast<double>(ns) / kNsPerMs; }
inline double nsToSec(int64_t ns) { return static_cast<double>(ns) / kNsPerSec; }

// A stamp as the raw clip format writes it ({"sec", "nsec"}), nsec in [0, 1e9).
struct SecNsec {
  int64_t sec = 0;
  int64_t nsec = 0;
};

inline SecNsec splitNs(int64_t ns) {
  SecNsec out;
  out.sec = ns / kNsPerSec;
  out.nsec = ns % kNsPerSec;
  if (out.nsec < 0) {  // floor division for stamps before the epoch
    out.nsec += kNsPerSec;
    out.sec -= 1;
  }
  return out;
}

}  // namespace recorder
}  // namespace surgsync
