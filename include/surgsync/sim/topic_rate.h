// Rate of one topic measured two ways: message arrivals (receiver's wall clock) and header stamps
// (the publisher's schedule). Used by nodes/topic_rates.cpp (demo, benchmarks) and the rostests.
#pragma once
#include <cstdint>
#include <optional>

namespace surgsync {
namespace sim {

class TopicRateMeter {
 public:
  // stamp_ns: the message's header stamp, nullopt for messages without a header.
  void add(int64_t arrival_ns, std::optional<int64_t> stamp_ns);
  int64_t count() const { return count_; }
  int64_t zeroStamps() const { return zero_stamps_; }
  // (messages - 1) / (last - first arrival); nullopt with fewer than two messages.
  std::optional<double> arrivalRateHz() const;
  // Same over the non-zero header stamps (min to max, so reordering does not matter).
  std::optional<double> stampRateHz() const;
  // Largest gap between consecutive arrivals.
  int64_t maxArrivalGapNs() const { return max_gap_ns_; }

 private:
  int64_t count_ = 0;
  int64_t first_arrival_ns_ = 0;
  int64_t last_arrival_ns_ = 0;
  int64_t max_gap_ns_ = 0;
  int64_t stamped_ = 0;
  int64_t zero_stamps_ = 0;
  int64_t min_stamp_ns_ = 0;
  int64_t max_stamp_ns_ = 0;
};

}  // namespace sim
}  // namespace surgsync
