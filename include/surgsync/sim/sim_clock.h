// The simulator's clock: CLOCK_REALTIME in int64 ns, the clock ros::Time::now() reads, so that
// header stamps and arrival times of other nodes are comparable.
#pragma once
#include <cstdint>

#include "surgsync/time_units.h"  // secToNs, msToNs, nsToSec: the one set of unit conversions

namespace surgsync {
namespace sim {

int64_t nowNs();
void sleepUntilNs(int64_t t_ns);

}  // namespace sim
}  // namespace surgsync
