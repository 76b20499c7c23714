// The simulator's clock: CLOCK_REALTIME in int64 ns, the clock ros::Time::now() reads, so that
// header stamps and arrival times of other nodes are comparable.
#pragma once
#include <cstdint>

namespace surgsync {
namespace sim {

int64_t nowNs();
void sleepUntilNs(int64_t t_ns);
constexpr int64_t secondsToNs(double seconds) { return static_cast<int64_t>(seconds * 1e9 + (seconds >= 0 ? 0.5 : -0.5)); }
constexpr int64_t millisecondsToNs(double ms) { return secondsToNs(ms * 1e-3); }
constexpr double nsToSeconds(int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

}  // namespace sim
}  // namespace surgsync
