#include "surgsync/online/thread_priority.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace surgsync {
namespace online {

bool setThisThreadRealtime(int priority, std::string* error) {
  if (priority == 0) return true;
  const int max_priority = sched_get_priority_max(SCHED_FIFO);
  if (priority < 1 || priority > max_priority) {
    *error = "real-time priority " + std::to_string(priority) + " is not in 0 (off) .. " +
             std::to_string(max_priority);
    return false;
  }
  sched_param param{};
  param.sched_priority = priority;
  const int status = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (status == 0) return true;
  if (status == EPERM) {
    rlimit limit{};
    getrlimit(RLIMIT_RTPRIO, &limit);
    *error = "real-time priority " + std::to_string(priority) + " not permitted (RLIMIT_RTPRIO " +
             std::to_string(limit.rlim_cur) + ", no CAP_SYS_NICE)";
  } else {
    *error = std::string("real-time priority ") + std::to_string(priority) + ": " + std::strerror(status);
  }
  return false;
}

bool setThisThreadNice(int nice, std::string* error) {
  // setpriority on a thread id: Linux gives each thread its own nice value.
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice) == 0) return true;
  *error = std::string("nice ") + std::to_string(nice) + ": " + std::strerror(errno);
  return false;
}

}  // namespace online
}  // namespace surgsync
