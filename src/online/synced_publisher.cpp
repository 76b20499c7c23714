#include "surgsync/online/synced_publisher.h"

#include "surgsync/online/latency_stats.h"
#include "surgsync/online/synced_frame.h"
#include "surgsync/online/thread_priority.h"
#include "surgsync/recorder/time_units.h"

#include "online_recorder_internal.h"  // nowNs

namespace surgsync {
namespace online {

SyncedPublisher::SyncedPublisher(ros::NodeHandle& private_nh, std::vector<recorder::StreamSpec> streams,
                                 std::vector<std::string> arms, size_t queue_size, int realtime_priority)
    : streams_(std::move(streams)),
      arms_(std::move(arms)),
      requested_realtime_priority_(realtime_priority),
      queue_(queue_size) {
  // roscpp's own per-subscriber queue: as short as ours, so that a slow TCP subscriber gets the
  // newest packets (its losses show as gaps in frame_index there).
  publisher_ = private_nh.advertise<SyncedFrame>("synced", static_cast<uint32_t>(queue_size));
  thread_ = std::thread(&SyncedPublisher::run, this);
}

SyncedPublisher::~SyncedPublisher() { stop(); }

void SyncedPublisher::offer(const Packet& packet, int64_t decided_after_ns, int64_t decided_ns) {
  ++offered_;
  if (publisher_.getNumSubscribers() == 0) {  // nobody listens: not even queued
    std::lock_guard<std::mutex> lock(mutex_);
    ++without_subscriber_;
    return;
  }
  queue_.push(Item{packet, decided_after_ns, decided_ns});  // a copy shares the image buffers
}

void SyncedPublisher::stop() {
  queue_.close();
  if (thread_.joinable()) thread_.join();
}

void SyncedPublisher::run() {
  // The matching thread has already said why when it is not permitted.
  std::string error;
  if (setThisThreadRealtime(requested_realtime_priority_, &error)) {
    realtime_priority_ = requested_realtime_priority_;
  }
  while (std::optional<Item> item = queue_.pop()) {
    if (publisher_.getNumSubscribers() == 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++without_subscriber_;
      continue;
    }
    const int64_t taken_ns = detail::nowNs();
    SyncedFramePtr frame = toSyncedFrame(item->packet, streams_, arms_);
    publisher_.publish(SyncedFrameConstPtr(frame));
    const int64_t now_ns = detail::nowNs();
    std::lock_guard<std::mutex> lock(mutex_);
    ++published_;
    latency_ms_.push_back(recorder::nsToMs(now_ns - item->decided_after_ns));
    decision_ms_.push_back(recorder::nsToMs(item->decided_ns - item->decided_after_ns));
    handoff_ms_.push_back(recorder::nsToMs(taken_ns - item->decided_ns));
    publish_ms_.push_back(recorder::nsToMs(now_ns - taken_ns));
  }
}

nlohmann::json SyncedPublisher::report() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"topic", publisher_.getTopic()},
          {"offered", offered_.load()},
          {"published", published_},
          {"dropped_queue_full", queue_.droppedCount()},
          {"without_subscriber", without_subscriber_},
          {"realtime_priority", realtime_priority_.load()},
          {"latency_ms", latencySummaryJson(summarize(latency_ms_))},
          {"decision_ms", latencySummaryJson(summarize(decision_ms_))},
          {"handoff_ms", latencySummaryJson(summarize(handoff_ms_))},
          {"publish_ms", latencySummaryJson(summarize(publish_ms_))}};
}

}  // namespace online
}  // namespace surgsync
