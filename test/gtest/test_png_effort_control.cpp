// PngEffortControl: the writers' PNG effort follows the queue fill, with a hold between changes.
#include <gtest/gtest.h>

#include "surgsync/online/png_effort_control.h"

using surgsync::online::PngEffortControl;

TEST(PngEffortControl, LowersStepByStepWhileTheQueueIsOverHalfFullThenRecovers) {
  PngEffortControl control(2, 0, true, 16);
  for (uint64_t i = 0; i < PngEffortControl::kHoldPackets - 1; ++i) EXPECT_EQ(control.effortFor(12), 2);
  EXPECT_EQ(control.effortFor(12), 1);  // after the hold: one step
  for (uint64_t i = 0; i < PngEffortControl::kHoldPackets - 1; ++i) EXPECT_EQ(control.effortFor(12), 1);
  EXPECT_EQ(control.effortFor(12), 0);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(control.effortFor(16), 0);  // never below stored
  for (int i = 0; i < 50; ++i) EXPECT_EQ(control.effortFor(5), 0);   // between the bounds: kept
  int effort = 0;
  for (int i = 0; i < 50; ++i) effort = control.effortFor(1);
  EXPECT_EQ(effort, 2);  // back up, never above the configured effort
  EXPECT_EQ(control.stats().lowered, 2u);
  EXPECT_EQ(control.stats().raised, 2u);
}

TEST(PngEffortControl, NeverLowersBelowTheMinimumEffort) {
  PngEffortControl control(2, 1, true, 16);
  int effort = 2;
  for (int i = 0; i < 100; ++i) effort = control.effortFor(16);  // queue full throughout
  EXPECT_EQ(effort, 1);
  EXPECT_EQ(control.stats().lowered, 1u);
}

TEST(PngEffortControl, NotAdaptiveKeepsTheConfiguredEffortAndCountsWrites) {
  PngEffortControl control(1, 0, false, 4);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(control.effortFor(4), 1);
  control.countWritten(1);
  control.countWritten(1);
  control.countWritten(0);
  const auto stats = control.stats();
  EXPECT_EQ(stats.written_at_effort[1], 2u);
  EXPECT_EQ(stats.written_at_effort[0], 1u);
  EXPECT_EQ(stats.lowered + stats.raised, 0u);
  EXPECT_THROW(PngEffortControl(3, 0, true, 4), std::invalid_argument);
  EXPECT_THROW(PngEffortControl(1, 2, true, 4), std::invalid_argument);
}
