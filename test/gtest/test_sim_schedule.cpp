// Sample and frame schedules with fault injection, and the tissue-contact input.
#include <gtest/gtest.h>

#include "surgsync/sim/schedule.h"
#include "surgsync/sim/tissue_contact.h"

namespace surgsync {
namespace sim {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kStart = 1'796'000'000'000'000'000LL;

TEST(SimSchedule, NoFaultsDeliversEachSampleAtItsStamp) {
  const KinematicsSchedule s(kStart, kMs, KinematicsFaults{}, 1);
  for (int64_t k : {0, 1, 999, 123456}) {
    EXPECT_EQ(s.sampleTimeNs(k), kStart + k * kMs);
    EXPECT_EQ(s.deliveryTimeNs(k), s.sampleTimeNs(k));
    EXPECT_FALSE(s.isPaused(Arm::PSM1, k));
    EXPECT_FALSE(s.hasZeroStamp(Arm::PSM1, k));
  }
}

TEST(SimSchedule, JitterDelaysWithinBoundsAndVaries) {
  KinematicsFaults faults;
  faults.jitter_ns = 2 * kMs;
  const KinematicsSchedule s(kStart, kMs, faults, 1);
  int64_t max_delay = 0;
  for (int64_t k = 0; k < 2000; ++k) {
    const int64_t delay = s.deliveryTimeNs(k) - s.sampleTimeNs(k);
    EXPECT_GE(delay, 0);
    EXPECT_LE(delay, 2 * kMs);
    max_delay = std::max(max_delay, delay);
  }
  EXPECT_GT(max_delay, kMs);
}

// Samples:   0 1 2 ... 99 | 100 101 102 103 104 105 ...
// Delivered: 0 1 2 ... 99 | ............... 104 104 104 104 104 (all at 104's time) 105
TEST(SimSchedule, BurstHoldsSamplesAndReleasesThemTogether) {
  KinematicsFaults faults;
  faults.burst_period_ns = 100 * kMs;
  faults.burst_samples = 5;
  const KinematicsSchedule s(kStart, kMs, faults, 1);
  EXPECT_EQ(s.deliveryTimeNs(99), s.sampleTimeNs(99));
  for (int64_t k = 100; k < 105; ++k) EXPECT_EQ(s.deliveryTimeNs(k), s.sampleTimeNs(104));
  EXPECT_EQ(s.deliveryTimeNs(105), s.sampleTimeNs(105));
  EXPECT_EQ(s.deliveryTimeNs(3), s.sampleTimeNs(3));  // no burst in the first period
  EXPECT_EQ(s.deliveryTimeNs(200), s.sampleTimeNs(204));
}

TEST(SimSchedule, PauseSilencesOneArmForItsWindow) {
  KinematicsFaults faults;
  faults.pause_arm = Arm::PSM2;
  faults.pause_start_ns = 1000 * kMs;
  faults.pause_duration_ns = 500 * kMs;
  const KinematicsSchedule s(kStart, kMs, faults, 1);
  EXPECT_FALSE(s.isPaused(Arm::PSM2, 999));
  EXPECT_TRUE(s.isPaused(Arm::PSM2, 1000));
  EXPECT_TRUE(s.isPaused(Arm::PSM2, 1499));
  EXPECT_FALSE(s.isPaused(Arm::PSM2, 1500));
  EXPECT_FALSE(s.isPaused(Arm::PSM1, 1200));
}

TEST(SimSchedule, ZeroStampOncePerPeriodOnOneArm) {
  KinematicsFaults faults;
  faults.zero_stamp_arm = Arm::ECM;
  faults.zero_stamp_period_ns = 1000 * kMs;
  const KinematicsSchedule s(kStart, kMs, faults, 1);
  int zeros = 0;
  for (int64_t k = 0; k < 5000; ++k) zeros += s.hasZeroStamp(Arm::ECM, k) ? 1 : 0;
  EXPECT_EQ(zeros, 4);  // k = 1000, 2000, 3000, 4000
  EXPECT_TRUE(s.hasZeroStamp(Arm::ECM, 2000));
  EXPECT_FALSE(s.hasZeroStamp(Arm::PSM1, 2000));
}

TEST(SimSchedule, FramesFollowTheirRateAndStampCarriesLatency) {
  const FrameSchedule s(kStart, 60.0, 20 * kMs, 0, 1);
  EXPECT_EQ(s.captureTimeNs(0), kStart);
  EXPECT_EQ(s.captureTimeNs(60), kStart + 1'000'000'000);
  EXPECT_EQ(s.captureTimeNs(1), kStart + 16'666'667);
  EXPECT_EQ(s.stampNs(7, 0), s.captureTimeNs(7) + 20 * kMs);
  EXPECT_EQ(s.firstFrameAtOrAfter(kStart + 16'666'667), 1);
  EXPECT_EQ(s.firstFrameAtOrAfter(kStart + 16'666'668), 2);
  EXPECT_EQ(s.firstFrameAtOrAfter(kStart - 5), 0);
}

TEST(SimSchedule, FrameJitterDiffersPerStream) {
  const FrameSchedule s(kStart, 30.0, 10 * kMs, 3 * kMs, 1);
  int differ = 0;
  for (int64_t k = 0; k < 100; ++k) {
    const int64_t a = s.stampNs(k, 0) - s.captureTimeNs(k);
    EXPECT_GE(a, 10 * kMs);
    EXPECT_LE(a, 13 * kMs);
    differ += s.stampNs(k, 0) != s.stampNs(k, 1) ? 1 : 0;
  }
  EXPECT_GT(differ, 90);
}

TEST(SimTissueContact, ReportsOnlyChanges) {
  cv::Matx44d camera_from_base = cv::Matx44d::eye();
  TissueContact contact(camera_from_base, 0.10);
  EXPECT_EQ(contact.update({0, 0, 0.09}), std::optional<bool>(false));  // first: report state
  EXPECT_EQ(contact.update({0, 0, 0.095}), std::nullopt);
  EXPECT_EQ(contact.update({0, 0, 0.101}), std::optional<bool>(true));
  EXPECT_EQ(contact.update({0, 0, 0.12}), std::nullopt);
  EXPECT_EQ(contact.update({0, 0, 0.05}), std::optional<bool>(false));
}

}  // namespace
}  // namespace sim
}  // namespace surgsync
