#include "surgsync/sim/schedule.h"

#include <cmath>

#include "surgsync/sim/seeded_random.h"

namespace surgsync {
namespace sim {

KinematicsSchedule::KinematicsSchedule(int64_t start_ns, int64_t period_ns,
                                       const KinematicsFaults& faults, uint64_t seed)
    : start_ns_(start_ns), period_ns_(period_ns), faults_(faults), seed_(seed) {}

int64_t KinematicsSchedule::jitterNs(int64_t k) const {
  if (faults_.jitter_ns <= 0) return 0;
  return static_cast<int64_t>(hashIndex(seed_, static_cast<uint64_t>(k)) %
                              static_cast<uint64_t>(faults_.jitter_ns + 1));
}

int64_t KinematicsSchedule::deliveryTimeNs(int64_t k) const {
  int64_t released = k;
  if (faults_.burst_period_ns > 0 && faults_.burst_samples > 1) {
    const int64_t samples_per_burst_period = std::max<int64_t>(1, faults_.burst_period_ns / period_ns_);
    const int64_t into_period = k % samples_per_burst_period;
    if (k >= samples_per_burst_period && into_period < faults_.burst_samples) {
      released = k - into_period + faults_.burst_samples - 1;  // held until the burst's last
    }
  }
  return sampleTimeNs(released) + jitterNs(released);
}

bool KinematicsSchedule::isPaused(Arm arm, int64_t k) const {
  if (!faults_.pause_arm || *faults_.pause_arm != arm || faults_.pause_duration_ns <= 0) {
    return false;
  }
  const int64_t since_start_ns = k * period_ns_;
  return since_start_ns >= faults_.pause_start_ns &&
         since_start_ns < faults_.pause_start_ns + faults_.pause_duration_ns;
}

bool KinematicsSchedule::hasZeroStamp(Arm arm, int64_t k) const {
  if (!faults_.zero_stamp_arm || *faults_.zero_stamp_arm != arm ||
      faults_.zero_stamp_period_ns <= 0 || k == 0) {
    return false;
  }
  const int64_t samples_per_period = std::max<int64_t>(1, faults_.zero_stamp_period_ns / period_ns_);
  return k % samples_per_period == 0;
}

FrameSchedule::FrameSchedule(int64_t anchor_ns, double rate_hz, int64_t latency_ns,
                             int64_t jitter_ns, uint64_t seed)
    : anchor_ns_(anchor_ns),
      rate_hz_(rate_hz),
      latency_ns_(latency_ns),
      jitter_ns_(jitter_ns),
      seed_(seed) {}

int64_t FrameSchedule::captureTimeNs(int64_t k) const {
  return anchor_ns_ + static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e9 / rate_hz_));
}

int64_t FrameSchedule::stampNs(int64_t k, int stream) const {
  int64_t jitter = 0;
  if (jitter_ns_ > 0) {
    const uint64_t draw = hashIndex(seed_ + static_cast<uint64_t>(stream) * 0x632BE59BD9B4E019ULL,
                                    static_cast<uint64_t>(k));
    jitter = static_cast<int64_t>(draw % static_cast<uint64_t>(jitter_ns_ + 1));
  }
  return captureTimeNs(k) + latency_ns_ + jitter;
}

int64_t FrameSchedule::firstFrameAtOrAfter(int64_t t_ns) const {
  int64_t k = static_cast<int64_t>(std::floor(static_cast<double>(t_ns - anchor_ns_) * rate_hz_ / 1e9));
  if (k < 0) k = 0;
  while (captureTimeNs(k) < t_ns) ++k;
  while (k > 0 && captureTimeNs(k - 1) >= t_ns) --k;
  return k;
}

}  // namespace sim
}  // namespace surgsync
