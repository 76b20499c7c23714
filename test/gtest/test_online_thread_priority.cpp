// thread_priority: the real-time request either takes effect or says why and changes nothing.
#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <string>
#include <thread>

#include "surgsync/online/thread_priority.h"

using surgsync::online::setThisThreadNice;
using surgsync::online::setThisThreadRealtime;

namespace {

struct Scheduling {
  int policy = -1;
  int priority = -1;
};

Scheduling current() {
  Scheduling s;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &s.policy, &param);
  s.priority = param.sched_priority;
  return s;
}

}  // namespace

TEST(ThreadPriority, ZeroLeavesTheThreadAsItIs) {
  std::thread([] {
    const Scheduling before = current();
    std::string error;
    EXPECT_TRUE(setThisThreadRealtime(0, &error));
    EXPECT_EQ(current().policy, before.policy);
    EXPECT_TRUE(error.empty());
  }).join();
}

TEST(ThreadPriority, OutOfRangeIsRefusedWithTheRange) {
  std::thread([] {
    std::string error;
    EXPECT_FALSE(setThisThreadRealtime(100, &error));
    EXPECT_NE(error.find("0 (off) .. 99"), std::string::npos) << error;
    EXPECT_FALSE(setThisThreadRealtime(-1, &error));
    EXPECT_EQ(current().policy, SCHED_OTHER);
  }).join();
}

// Runs where it is permitted (root, RLIMIT_RTPRIO) and where it is not: both outcomes are checked.
TEST(ThreadPriority, RealtimeTakesEffectOrSaysWhyAndChangesNothing) {
  std::thread([] {
    std::string error;
    const bool ok = setThisThreadRealtime(5, &error);
    const Scheduling after = current();
    if (ok) {
      EXPECT_EQ(after.policy, SCHED_FIFO);
      EXPECT_EQ(after.priority, 5);
    } else {
      EXPECT_NE(error.find("not permitted (RLIMIT_RTPRIO"), std::string::npos) << error;
      EXPECT_EQ(after.policy, SCHED_OTHER);
    }
  }).join();
}

TEST(ThreadPriority, NiceIsPerThread) {
  const int process_nice = getpriority(PRIO_PROCESS, 0);
  std::thread([] {
    std::string error;
    ASSERT_TRUE(setThisThreadNice(15, &error)) << error;
    EXPECT_EQ(getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))), 15);
  }).join();
  EXPECT_EQ(getpriority(PRIO_PROCESS, 0), process_nice);
}
