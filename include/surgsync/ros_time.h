// The one conversion between int64 ns (every stamp in logic, surgsync/time_units.h) and ros::Time
// (header stamps), for the recorders and the simulator alike.
#pragma once

#include <algorithm>
#include <cstdint>

#include <ros/time.h>

namespace surgsync {

inline int64_t rosTimeToNs(const ros::Time& time) { return static_cast<int64_t>(time.toNSec()); }

// A ros::Time cannot be before the epoch: negative times are clamped to 0.
inline ros::Time rosTimeFromNs(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(std::max<int64_t>(0, t_ns)));
  return t;
}

}  // namespace surgsync
