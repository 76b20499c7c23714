// TopicRateMeter: arrival and stamp rates, zero stamps, gaps.
#include <gtest/gtest.h>

#include "surgsync/sim/topic_rate.h"

namespace surgsync {
namespace sim {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(SimTopicRate, NothingOrOneMessageHasNoRate) {
  TopicRateMeter m;
  EXPECT_FALSE(m.arrivalRateHz());
  m.add(5 * kMs, 5 * kMs);
  EXPECT_EQ(m.count(), 1);
  EXPECT_FALSE(m.arrivalRateHz());
  EXPECT_FALSE(m.stampRateHz());
}

// Stamps:   1 2 3 ... 1000 ms (sample 500 goes out with stamp 0)
// Arrivals: bursts of 10 every 10 ms
TEST(SimTopicRate, BurstyArrivalsKeepTheStampRate) {
  TopicRateMeter m;
  for (int64_t k = 0; k < 1000; ++k) {
    const int64_t arrival = (k / 10) * 10 * kMs + 9 * kMs;
    m.add(arrival, k == 500 ? 0 : (k + 1) * kMs);
  }
  EXPECT_EQ(m.count(), 1000);
  EXPECT_EQ(m.zeroStamps(), 1);
  EXPECT_NEAR(*m.stampRateHz(), 998.0 / 0.999, 1e-9);
  EXPECT_NEAR(*m.arrivalRateHz(), 999.0 / 0.990, 1e-9);
  EXPECT_EQ(m.maxArrivalGapNs(), 10 * kMs);
}

TEST(SimTopicRate, MessagesWithoutHeaderOnlyHaveAnArrivalRate) {
  TopicRateMeter m;
  for (int64_t k = 0; k < 11; ++k) m.add(k * 100 * kMs, std::nullopt);
  EXPECT_NEAR(*m.arrivalRateHz(), 10.0, 1e-9);
  EXPECT_FALSE(m.stampRateHz());
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
