// The fast PNG encoder's effort for each packet, from the writer queue's fill: when the writers
// fall behind, cheaper PNGs (larger files) keep every packet instead of dropping the oldest; once
// the queue drains, the effort goes back up. No ROS; shared by all writer threads.
//
//   queue over half full   -> one step lower (down to min_effort; 0 is stored)
//   queue under an eighth  -> one step higher (up to the configured effort)
//   at most one change per kHoldPackets decisions, so that one burst does not swing it
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>

namespace surgsync {
namespace online {

class PngEffortControl {
 public:
  static constexpr int kMaxEffort = 2;
  static constexpr uint64_t kHoldPackets = 8;

  struct Stats {
    uint64_t lowered = 0;
    uint64_t raised = 0;
    std::array<uint64_t, kMaxEffort + 1> written_at_effort{};  // packets written at each effort
  };

  // adaptive false: always `max_effort`. adaptive: between min_effort and max_effort.
  PngEffortControl(int max_effort, int min_effort, bool adaptive, size_t queue_capacity);

  // The effort for the packet about to be encoded, with `queued` packets still waiting.
  int effortFor(size_t queued);
  void countWritten(int effort);
  Stats stats() const;
  int current() const;

 private:
  const int max_effort_;
  const int min_effort_;
  const bool adaptive_;
  const size_t capacity_;
  mutable std::mutex mutex_;
  int effort_;
  uint64_t decisions_ = 0;
  uint64_t changed_at_ = 0;
  Stats stats_;
};

}  // namespace online
}  // namespace surgsync
