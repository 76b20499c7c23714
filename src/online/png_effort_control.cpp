#include "surgsync/online/png_effort_control.h"

#include <algorithm>
#include <stdexcept>

namespace surgsync {
namespace online {

PngEffortControl::PngEffortControl(int max_effort, int min_effort, bool adaptive, size_t queue_capacity)
    : max_effort_(max_effort),
      min_effort_(min_effort),
      adaptive_(adaptive),
      capacity_(queue_capacity),
      effort_(max_effort) {
  if (max_effort < 0 || max_effort > kMaxEffort) throw std::invalid_argument("effort must be 0..2");
  if (min_effort < 0 || min_effort > max_effort) {
    throw std::invalid_argument("min effort must be 0..max effort");
  }
  if (queue_capacity == 0) throw std::invalid_argument("queue capacity must be > 0");
}

int PngEffortControl::effortFor(size_t queued) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++decisions_;
  if (!adaptive_ || decisions_ < changed_at_ + kHoldPackets) return effort_;
  if (2 * queued > capacity_ && effort_ > min_effort_) {
    --effort_;
    ++stats_.lowered;
    changed_at_ = decisions_;
  } else if (8 * queued < capacity_ && effort_ < max_effort_) {
    ++effort_;
    ++stats_.raised;
    changed_at_ = decisions_;
  }
  return effort_;
}

void PngEffortControl::countWritten(int effort) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.written_at_effort.at(static_cast<size_t>(std::clamp(effort, 0, kMaxEffort)));
}

PngEffortControl::Stats PngEffortControl::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

int PngEffortControl::current() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return effort_;
}

}  // namespace online
}  // namespace surgsync
