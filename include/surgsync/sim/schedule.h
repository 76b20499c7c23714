// When each simulated sample and frame exists and when it is delivered: pure functions of the
// sample index, so the publishing loops stay thin and the fault injection is unit-tested.
#pragma once
#include <cstdint>
#include <optional>

#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

struct KinematicsFaults {
  int64_t jitter_ns = 0;        // delivery delayed by a uniform draw in [0, jitter_ns]
  int64_t burst_period_ns = 0;  // 0: no bursts; else every period, burst_samples are held
  int burst_samples = 0;        // and delivered at once with the last of them
  std::optional<Arm> pause_arm;  // that arm publishes nothing in the pause window
  int64_t pause_start_ns = 0;    // relative to the schedule start
  int64_t pause_duration_ns = 0;
  std::optional<Arm> zero_stamp_arm;  // one sample of that arm per period goes out with stamp 0
  int64_t zero_stamp_period_ns = 0;
};

// Sample k of the controller loop: scheduled at start_ns + k * period_ns (its header stamp).
class KinematicsSchedule {
 public:
  KinematicsSchedule(int64_t start_ns, int64_t period_ns, const KinematicsFaults& faults,
                     uint64_t seed);
  int64_t sampleTimeNs(int64_t k) const { return start_ns_ + k * period_ns_; }
  // Wall time at which sample k is handed to the publisher (>= its sample time).
  int64_t deliveryTimeNs(int64_t k) const;
  bool isPaused(Arm arm, int64_t k) const;
  bool hasZeroStamp(Arm arm, int64_t k) const;
  int64_t periodNs() const { return period_ns_; }

 private:
  int64_t jitterNs(int64_t k) const;

  int64_t start_ns_;
  int64_t period_ns_;
  KinematicsFaults faults_;
  uint64_t seed_;
};

// Frame k of a camera: captured at anchor_ns + round(k * 1e9 / rate_hz), header stamp = capture
// + latency + a uniform draw in [0, jitter_ns] (per stream, so left and right differ).
class FrameSchedule {
 public:
  FrameSchedule(int64_t anchor_ns, double rate_hz, int64_t latency_ns, int64_t jitter_ns,
                uint64_t seed);
  int64_t captureTimeNs(int64_t k) const;
  int64_t stampNs(int64_t k, int stream) const;
  // The first frame whose capture time is at or after t_ns.
  int64_t firstFrameAtOrAfter(int64_t t_ns) const;
  int64_t latencyNs() const { return latency_ns_; }

 private:
  int64_t anchor_ns_;
  double rate_hz_;
  int64_t latency_ns_;
  int64_t jitter_ns_;
  uint64_t seed_;
};

}  // namespace sim
}  // namespace surgsync
