// NearestSyncPolicy driven with fake stamps, no master. Timelines: one column = 1 ms unless a case
// says otherwise; R = reference (left image), lower-case letters = samples of another stream,
// ^ = the sample the policy must pick.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "surgsync/online/nearest_sync_policy.h"
#include "surgsync/recorder/time_units.h"

using namespace surgsync::online;
using surgsync::recorder::msToNs;

namespace {

constexpr int64_t kBase = 1000000000000;  // a realistic epoch-ish stamp, 1000 s
int64_t at(double ms) { return kBase + msToNs(ms); }

using Policy = NearestSyncPolicy<int>;

// Reference + one required nearest stream "a", tolerance 10 ms, arrival wait 5 ms.
Policy twoStreams(int64_t arrival_wait_ns = msToNs(5)) {
  return Policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"a", true, StreamMode::kNearest, msToNs(10)}},
                msToNs(1000), arrival_wait_ns);
}

}  // namespace

// ref:    ..........R..........|      | = R + tolerance: the end of the matching window
// a:      .....a......b..........c    a at -5 ms, b at +3 ms, c at +11 ms
// output: nothing until a sample past the window (c) arrives, then R with b (the closest)
TEST(NearestSyncPolicy, ClosestSampleAcrossTheBoundary) {
  Policy policy = twoStreams();
  policy.add(1, at(95), 1);
  policy.add(0, at(100), 0);
  EXPECT_TRUE(policy.process(at(101)).empty());  // no sample after R yet, deadline not passed
  policy.add(1, at(103), 2);
  EXPECT_TRUE(policy.process(at(104)).empty());  // b is inside the window: a closer one may come
  policy.add(1, at(111), 3);
  auto matches = policy.process(at(111));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].reference_ns, at(100));
  ASSERT_TRUE(matches[0].samples[1]);
  EXPECT_EQ(matches[0].samples[1]->payload, 2);
  EXPECT_EQ(matches[0].samples[1]->stamp_ns, at(103));
}

// ref:    ..........R..........|.....|   deadline = R + tolerance (10) + arrival wait (5)
// a:      .........a...........
// output: R with a, decided at the deadline (nothing after R ever came)
TEST(NearestSyncPolicy, DecidesAtTheDeadlineWhenNothingFollows) {
  Policy policy = twoStreams();
  policy.add(1, at(99), 7);
  policy.add(0, at(100), 0);
  EXPECT_TRUE(policy.process(at(114.999)).empty());
  auto matches = policy.process(at(115));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, 7);
}

// ref:    R
// a:      a at exactly -10 ms (admitted); nearest at +10 ms + 1 ns (too late); at -10 ms - 1 ns
//         (too early)
TEST(NearestSyncPolicy, ToleranceEdgesAreInclusive) {
  {
    Policy policy = twoStreams();
    policy.add(0, at(100), 0);
    policy.add(1, at(90), 1);
    policy.add(1, at(120), 2);  // after R, farther than a
    auto matches = policy.process(at(120));
    ASSERT_EQ(matches.size(), 1u);
    EXPECT_EQ(matches[0].samples[1]->stamp_ns, at(90));
  }
  {
    Policy policy = twoStreams();
    policy.add(1, at(80), 0);  // a was already publishing
    policy.add(0, at(100), 0);
    policy.add(1, at(110) + 1, 1);
    EXPECT_TRUE(policy.process(at(111)).empty());
    EXPECT_EQ(policy.stats().dropped, 1u);
    EXPECT_EQ(policy.stats().streams[1].misses[static_cast<int>(MissCause::kTooLate)], 1u);
  }
  {
    Policy policy = twoStreams();
    policy.add(1, at(90) - 1, 1);
    policy.add(0, at(100), 0);
    EXPECT_TRUE(policy.process(at(200)).empty());
    EXPECT_EQ(policy.stats().streams[1].misses[static_cast<int>(MissCause::kTooEarly)], 1u);
  }
}

// ref:    R (stamp 0) .... R
// a:      0 (stamp 0) ..... (nothing else)
// output: nothing; both zero stamps rejected on arrival, R dropped as "missing"
TEST(NearestSyncPolicy, ZeroStampsAreNeverMatched) {
  Policy policy = twoStreams();
  EXPECT_FALSE(policy.add(0, 0, 0));
  EXPECT_FALSE(policy.add(1, 0, 1));
  EXPECT_TRUE(policy.add(0, at(100), 0));
  EXPECT_TRUE(policy.process(at(200)).empty());
  EXPECT_EQ(policy.stats().streams[0].zero_stamps, 1u);
  EXPECT_EQ(policy.stats().streams[1].zero_stamps, 1u);
  EXPECT_EQ(policy.stats().streams[1].misses[static_cast<int>(MissCause::kMissing)], 1u);
  EXPECT_EQ(policy.stats().dropped, 1u);
}

// arrival order: a@103, a@98, R@100, a@101   (stamps in ms)
// ref:    ..R...
// a:      98 . 101 . 103     -> 101 (closest), although it arrived last
TEST(NearestSyncPolicy, OutOfOrderArrival) {
  Policy policy = twoStreams();
  policy.add(1, at(103), 3);
  policy.add(1, at(98), 1);
  policy.add(0, at(100), 0);
  policy.add(1, at(101), 2);
  auto matches = policy.process(at(115));  // 103 is inside the window: decided at the deadline
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, 2);
  EXPECT_EQ(policy.stats().streams[1].out_of_order, 2u);  // 98 and 101 came after 103
}

// ref:    ....R1....R2          R0 arrives after R2 was decided: discarded, counted
TEST(NearestSyncPolicy, LateReferenceIsDiscardedNotReordered) {
  Policy policy = twoStreams();
  policy.add(1, at(100), 1);
  policy.add(1, at(200), 2);
  policy.add(1, at(300), 3);
  policy.add(0, at(100), 0);
  policy.add(0, at(200), 0);
  EXPECT_EQ(policy.process(at(300)).size(), 2u);
  EXPECT_FALSE(policy.add(0, at(150), 0));
  EXPECT_EQ(policy.stats().out_of_order_references, 1u);
}

// a tie: a@95 and b@105 are both 5 ms from R: the earlier one wins
TEST(NearestSyncPolicy, TieGoesToTheEarlierSample) {
  Policy policy = twoStreams();
  policy.add(1, at(95), 1);
  policy.add(1, at(105), 2);
  policy.add(0, at(100), 0);
  auto matches = policy.process(at(115));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, 1);
}

// One column = 50 ms.
// ref:      .R1..R2....R3
// contact:  ..1.....0...        held state, max age 200 ms
// output:   R1 (no state yet: absent, still admitted), R2 with 1, R3 with 0
TEST(NearestSyncPolicy, HeldOptionalStreamTakesTheLatestStateAtOrBefore) {
  Policy policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"contact", false, StreamMode::kHeld, msToNs(200)}},
                msToNs(1000), msToNs(5));
  policy.add(0, at(50), 0);
  policy.add(1, at(100), 1);
  policy.add(0, at(200), 0);
  policy.add(1, at(300), 0);
  policy.add(0, at(400), 0);
  auto matches = policy.process(at(1000));
  ASSERT_EQ(matches.size(), 3u);
  EXPECT_FALSE(matches[0].samples[1]);
  EXPECT_EQ(matches[1].samples[1]->payload, 1);
  EXPECT_EQ(matches[1].samples[1]->stamp_ns, at(100));
  EXPECT_EQ(matches[2].samples[1]->payload, 0);
  EXPECT_EQ(policy.stats().streams[1].misses[static_cast<int>(MissCause::kTooLate)], 1u);
  EXPECT_EQ(policy.stats().dropped, 0u);
}

// ref:      R
// contact:  1 ........ (older than the 200 ms max age)   -> absent, frame admitted
TEST(NearestSyncPolicy, HeldStateOlderThanItsMaxAgeIsAbsent) {
  Policy policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"contact", false, StreamMode::kHeld, msToNs(200)}},
                msToNs(1000), msToNs(5));
  policy.add(1, at(0), 1);
  policy.add(0, at(201), 0);
  auto matches = policy.process(at(300));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_FALSE(matches[0].samples[1]);
  EXPECT_EQ(policy.stats().streams[1].misses[static_cast<int>(MissCause::kTooEarly)], 1u);
}

// Three streams: b is required and silent.
// ref:  R......
// a:    a......
// b:    .......   -> R dropped once; the cause is counted on b only
TEST(NearestSyncPolicy, DropsAreCountedPerStreamAndCause) {
  Policy policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"a", true, StreamMode::kNearest, msToNs(10)},
                 {"b", true, StreamMode::kNearest, msToNs(10)}},
                msToNs(1000), msToNs(5));
  policy.add(0, at(100), 0);
  policy.add(1, at(100), 1);
  EXPECT_TRUE(policy.process(at(200)).empty());
  EXPECT_EQ(policy.stats().dropped, 1u);
  EXPECT_EQ(policy.stats().streams[1].misses_total(), 0u);
  EXPECT_EQ(policy.stats().streams[2].misses[static_cast<int>(MissCause::kMissing)], 1u);
}

// ref:    R1 ... | cut-off ... R2
// a:      a1 (before R1 only)
// flush(cut-off): R1 decided with what is there (no waiting), R2 discarded as after the cut-off
TEST(NearestSyncPolicy, FlushDecidesUpToTheCutoff) {
  Policy policy = twoStreams();
  policy.add(1, at(99), 1);
  policy.add(0, at(100), 0);
  policy.add(0, at(300), 0);
  EXPECT_TRUE(policy.process(at(101)).empty());
  auto matches = policy.flush(at(200));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].reference_ns, at(100));
  EXPECT_EQ(policy.stats().after_cutoff, 1u);
  EXPECT_EQ(policy.pendingReferences(), 0u);
}

// a 1 kHz stream and no reference for 2 s: the buffer keeps about buffer_span (1 s) of it
TEST(NearestSyncPolicy, BuffersAreBoundedByTimeSpan) {
  Policy policy = twoStreams();
  for (int i = 1; i <= 2000; ++i) policy.add(1, at(i), i);
  EXPECT_LE(policy.buffered(1), 1001u);
  EXPECT_GE(policy.buffered(1), 999u);
  EXPECT_EQ(policy.stats().streams[1].evicted, 2000u - policy.buffered(1));
}

TEST(NearestSyncPolicy, RejectsNonPositiveTolerance) {
  EXPECT_THROW(Policy({{"left", true, StreamMode::kNearest, 0}}, msToNs(1000), 0),
               std::invalid_argument);
}

// ref:    R1 ..... R2
// a:      ....a1 ... a2     a's first sample comes after R1: a was not connected at R1, so a
//                           sample nearer to R1 may have been missed. R1 is discarded (counted
//                           as before_start), R2 is matched.
TEST(NearestSyncPolicy, ReferencesBeforeAStreamStartedAreNotMatched) {
  Policy policy = twoStreams();
  policy.add(0, at(100), 0);
  policy.add(1, at(102), 1);
  policy.add(0, at(110), 0);
  policy.add(1, at(112), 2);
  policy.add(1, at(121), 3);  // past R2's window
  auto matches = policy.process(at(121));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].reference_ns, at(110));
  EXPECT_EQ(matches[0].samples[1]->payload, 2);
  EXPECT_EQ(policy.stats().before_start, 1u);
  EXPECT_EQ(policy.stats().dropped, 0u);
}

// ref:    R1 .. | cut-off .. R2 R3       R2 was buffered before the stop, R3 arrives after it:
// a:      a1 ......... a2 ...            both are discarded; R1 is still decided normally
TEST(NearestSyncPolicy, CutoffDiscardsLaterReferencesButStillDecidesEarlierOnes) {
  Policy policy = twoStreams();
  policy.add(1, at(99), 1);
  policy.add(0, at(100), 0);
  policy.add(0, at(250), 0);
  policy.setCutoff(at(200));
  EXPECT_FALSE(policy.add(0, at(300), 0));
  EXPECT_EQ(policy.stats().after_cutoff, 2u);
  EXPECT_EQ(policy.pendingBeforeCutoff(), 1u);
  policy.add(1, at(101), 2);
  policy.add(1, at(111), 3);
  auto matches = policy.process(at(111));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].reference_ns, at(100));
  EXPECT_EQ(policy.pendingBeforeCutoff(), 0u);
}

// A pair sent swapped around R (a loaded controller; reliability_faults.test injects it).
// One column = 1 ms from 90 ms; | = R + tolerance, the end of R's matching window.
// ref:     ..........R.........|..........
// a:       ........p..g......n.........n2.    g (+1 ms) is the nearest
// arrival: p, R, n, g, n2   (g is sent after n)
// output:  nothing while only n (inside the window) is after R; R with g once n2 is past the
//          window. Deciding on the first sample after R would have taken n.
TEST(NearestSyncPolicy, SwappedPairStillGivesTheNearestSample) {
  Policy policy = twoStreams(msToNs(500));
  policy.add(1, at(98), 1);    // p
  policy.add(0, at(100), 0);   // R
  policy.add(1, at(108), 3);   // n
  EXPECT_TRUE(policy.process(at(108)).empty());
  policy.add(1, at(101), 2);   // g, late
  EXPECT_TRUE(policy.process(at(109)).empty());
  policy.add(1, at(118), 4);   // n2
  auto matches = policy.process(at(118));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, 2);
  EXPECT_EQ(policy.stats().streams[1].out_of_order, 1u);
}

// One column = 1 ms from 90 ms; the second | is the deadline (window end + arrival wait 5 ms).
// ref:     ..........R.........|....|.
// a:       ........p......n...........    nothing past the window ever comes
// output:  R with p (the nearer), decided at the deadline, not when n arrives
TEST(NearestSyncPolicy, InsideTheWindowOnlyDecidesAtTheDeadline) {
  Policy policy = twoStreams();
  policy.add(1, at(98), 1);
  policy.add(0, at(100), 0);
  policy.add(1, at(105), 2);
  EXPECT_TRUE(policy.process(at(114.999)).empty());
  auto matches = policy.process(at(115));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, 1);
}

// arrival:  a@95, a@95 again (re-sent, other payload), R@100, a@105, a@111
// output:   the first copy of 95 is kept (R takes it: tie with 105 goes to the earlier), the
//           second is rejected and counted
TEST(NearestSyncPolicy, DuplicateStampsAreCountedAndTheFirstCopyKept) {
  Policy policy = twoStreams();
  EXPECT_TRUE(policy.add(1, at(95), 1));
  EXPECT_FALSE(policy.add(1, at(95), 9));
  policy.add(0, at(100), 0);
  policy.add(1, at(105), 2);
  policy.add(1, at(111), 3);
  EXPECT_FALSE(policy.add(1, at(105), 8));  // also a duplicate of an older buffered sample
  auto matches = policy.process(at(111));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, 1);
  EXPECT_EQ(policy.stats().streams[1].duplicate_stamps, 2u);
  EXPECT_EQ(policy.stats().streams[1].out_of_order, 0u);
}

// Each sample arrives at its stamp except J, received at 106 ms but stamped 1606 ms (1.5 s ahead,
// max stamp lead 500 ms): J is counted as a clock jump and never buffered (buffered, it would end
// every wait for the next 1.5 s and push real samples out of the buffer); a sample 499 ms ahead
// (a clock offset between machines) is accepted.
TEST(NearestSyncPolicy, StampsFarAheadOfTheirArrivalAreClockJumps) {
  Policy policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"a", true, StreamMode::kNearest, msToNs(10)}},
                msToNs(3000), msToNs(500), msToNs(500));
  policy.add(1, at(95), 1, at(95));
  policy.add(0, at(100), 0, at(100));
  policy.add(1, at(105), 2, at(105));
  EXPECT_FALSE(policy.add(1, at(1606), 7, at(106)));  // 1.5 s ahead of its arrival
  EXPECT_TRUE(policy.add(1, at(107) + msToNs(499), 5, at(107)));  // within the lead: accepted
  EXPECT_EQ(policy.stats().streams[1].stamp_jumps, 1u);
  EXPECT_EQ(policy.buffered(1), 3u);
}

// Stream a at 1 kHz, each sample received 30 ms after its stamp (a loaded publisher); references
// every 16 ms from 100 ms, received 1 ms after their stamp. At 150 ms one sample S arrives stamped
// 550 ms (400 ms ahead of its arrival: under max stamp lead). Before the fix S ended every wait
// up to 540 ms at once: the references of 150-540 ms were decided before their real samples came
// and dropped as too early. Now S is counted as ahead and every reference is matched with its
// real, coincident sample (where S itself falls a real sample coincides, so S is nobody's nearest).
TEST(NearestSyncPolicy, OneSampleStampedAheadCostsNoOtherReference) {
  Policy policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"a", true, StreamMode::kNearest, msToNs(10)}},
                msToNs(2000), msToNs(500), msToNs(500));
  std::vector<NearestSyncPolicy<int>::Match> matches;
  int references = 0;
  for (int now_ms = 90; now_ms <= 800; ++now_ms) {
    const int64_t now = at(now_ms);
    policy.add(1, at(now_ms - 30), now_ms - 30, now);
    const int ref_ms = now_ms - 1;
    if (ref_ms >= 100 && ref_ms <= 700 && (ref_ms - 100) % 16 == 0) {
      policy.add(0, at(ref_ms), ref_ms, now);
      ++references;
    }
    if (now_ms == 150) EXPECT_TRUE(policy.add(1, at(550) + 1, -1, now));  // buffered: may be nearest
    for (auto& m : policy.process(now)) matches.push_back(std::move(m));
  }
  for (auto& m : policy.flush(at(800))) matches.push_back(std::move(m));
  EXPECT_EQ(policy.stats().streams[1].ahead, 1u);
  EXPECT_EQ(policy.stats().dropped, 0u);
  EXPECT_EQ(policy.stats().streams[1].out_of_order, 0u);  // the real samples after S are in order
  ASSERT_EQ(matches.size(), static_cast<size_t>(references));
  for (const auto& m : matches) {
    ASSERT_TRUE(m.samples[1]);
    EXPECT_EQ(m.samples[1]->stamp_ns, m.reference_ns);  // its own coincident sample
  }
}

// The same sample stamped ahead, but references whose window it falls into have no real sample
// closer than it: it is used there (it touches those frames), and only there.
TEST(NearestSyncPolicy, AheadSampleIsStillTheNearestWhereItIsTheClosest) {
  Policy policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                 {"a", true, StreamMode::kNearest, msToNs(10)}},
                msToNs(2000), msToNs(20), msToNs(500));
  for (int ms = 0; ms <= 20; ++ms) policy.add(1, at(ms), ms, at(ms));
  EXPECT_TRUE(policy.add(1, at(300), -1, at(21)));  // 279 ms ahead of its arrival
  policy.add(0, at(298), 0, at(22));                // a reference near S, arriving early
  // The stream's real samples stop (an arm pause): R is decided at its deadline with S.
  EXPECT_TRUE(policy.process(at(298 + 9)).empty());
  auto matches = policy.process(at(298 + 10 + 20));
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].samples[1]->payload, -1);
  EXPECT_EQ(policy.stats().streams[1].ahead, 1u);
}

// ref:    R...........|        (60 Hz references, tolerance 10 ms)
// a:      aaaaaaaaaaaaa^       1 kHz; only the first sample past the window (^) can decide R
// c:      .....c.....c.....    held, 5 ms heartbeat: the first one after R can
// Invariant: after an add that mayDecide() calls idle, process() decides nothing (before any
// deadline); processing only after the adds it flags gives the same packets as after every add.
TEST(NearestSyncPolicy, MayDecideFlagsEverySampleThatCanDecide) {
  auto make = [] {
    return Policy({{"left", true, StreamMode::kNearest, msToNs(10)},
                   {"a", true, StreamMode::kNearest, msToNs(10)},
                   {"contact", true, StreamMode::kHeld, msToNs(200)}},
                  msToNs(1000), msToNs(10000));  // deadlines far away: only samples decide
  };
  Policy every = make();
  Policy flagged = make();
  std::vector<int64_t> from_every;
  std::vector<int64_t> from_flagged;
  size_t idle_adds = 0;
  uint32_t lcg = 12345;
  auto jitter_ms = [&lcg] {  // arrival jitter 0..7 ms: the camera arrives after some kinematics
    lcg = lcg * 1664525u + 1013904223u;
    return static_cast<double>(lcg >> 29);
  };
  struct Arrival {
    double arrive_ms;
    size_t stream;
    double stamp_ms;
  };
  std::vector<Arrival> arrivals;
  for (int k = 0; k < 2000; ++k) arrivals.push_back({k + 0.1, 1, static_cast<double>(k)});
  for (int k = 0; k < 400; ++k) arrivals.push_back({k * 5.0 + 0.2, 2, k * 5.0});
  for (int k = 1; k < 100; ++k) arrivals.push_back({k * 16.667 + jitter_ms(), 0, k * 16.667});
  std::stable_sort(arrivals.begin(), arrivals.end(),
                   [](const Arrival& x, const Arrival& y) { return x.arrive_ms < y.arrive_ms; });
  for (const Arrival& a : arrivals) {
    const int64_t stamp_ns = at(a.stamp_ms);
    const int64_t now_ns = at(a.arrive_ms);
    ASSERT_TRUE(every.add(a.stream, stamp_ns, 0));
    for (const auto& m : every.process(now_ns)) from_every.push_back(m.reference_ns);
    ASSERT_TRUE(flagged.add(a.stream, stamp_ns, 0));
    if (flagged.mayDecide(a.stream, stamp_ns)) {
      for (const auto& m : flagged.process(now_ns)) from_flagged.push_back(m.reference_ns);
    } else {
      ++idle_adds;
      ASSERT_TRUE(flagged.process(now_ns).empty()) << "an unflagged sample decided, stream "
                                                   << a.stream << " at " << a.stamp_ms << " ms";
    }
  }
  EXPECT_EQ(from_flagged, from_every);
  EXPECT_GE(from_every.size(), 97u);
  EXPECT_GT(idle_adds, arrivals.size() * 8 / 10);  // most samples need no decision
}
