// Scheduling of the online recorder's threads (Linux; ROS-free).
//
// On two saturated cores the live packets' tail latency is scheduling delay: the matching and
// ~synced threads wait behind PNG writers and 24,000 kinematic callbacks a second. The two
// latency-critical threads may ask for a real-time priority (SCHED_FIFO, ~realtime_priority; off by
// default: on two cores each wake-up preempts a writer, which cost ~17 % of the written rate).
// Unprivileged users get it only where the system grants it (RLIMIT_RTPRIO, e.g.
// /etc/security/limits.d, or CAP_SYS_NICE). The writers, the bulk of the CPU, go below normal
// priority (nice), which needs no right.
#pragma once

#include <string>

namespace surgsync {
namespace online {

// The calling thread to SCHED_FIFO at `priority` (1-99). 0: leaves it as it is and returns true.
// False with the reason in *error (not permitted, with the RLIMIT_RTPRIO limit; or out of range);
// the thread's scheduling is then unchanged.
bool setThisThreadRealtime(int priority, std::string* error);

// The calling thread's nice value to `nice` (0-19: lower priority needs no right).
bool setThisThreadNice(int nice, std::string* error);

}  // namespace online
}  // namespace surgsync
