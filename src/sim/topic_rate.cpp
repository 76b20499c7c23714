#include "surgsync/sim/topic_rate.h"

#include <algorithm>

namespace surgsync {
namespace sim {

void TopicRateMeter::add(int64_t arrival_ns, std::optional<int64_t> stamp_ns) {
  if (count_ == 0) {
    first_arrival_ns_ = arrival_ns;
  } else {
    max_gap_ns_ = std::max(max_gap_ns_, arrival_ns - last_arrival_ns_);
  }
  last_arrival_ns_ = arrival_ns;
  ++count_;
  if (!stamp_ns) return;
  if (*stamp_ns == 0) {
    ++zero_stamps_;
    return;
  }
  if (stamped_ == 0) {
    min_stamp_ns_ = max_stamp_ns_ = *stamp_ns;
  } else {
    min_stamp_ns_ = std::min(min_stamp_ns_, *stamp_ns);
    max_stamp_ns_ = std::max(max_stamp_ns_, *stamp_ns);
  }
  ++stamped_;
}

std::optional<double> TopicRateMeter::arrivalRateHz() const {
  if (count_ < 2 || last_arrival_ns_ == first_arrival_ns_) return std::nullopt;
  return (count_ - 1) * 1e9 / static_cast<double>(last_arrival_ns_ - first_arrival_ns_);
}

std::optional<double> TopicRateMeter::stampRateHz() const {
  if (stamped_ < 2 || max_stamp_ns_ == min_stamp_ns_) return std::nullopt;
  return (stamped_ - 1) * 1e9 / static_cast<double>(max_stamp_ns_ - min_stamp_ns_);
}

}  // namespace sim
}  // namespace surgsync
