// The simulator nodes' one conversion from int64 ns (their clock) to ros::Time (header stamps).
#pragma once
#include <algorithm>
#include <cstdint>

#include <ros/time.h>

namespace surgsync {
namespace sim {

// Negative times (before the epoch) cannot be a ros::Time: clamped to 0.
inline ros::Time rosTimeFromNs(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(std::max<int64_t>(0, t_ns)));
  return t;
}

}  // namespace sim
}  // namespace surgsync
