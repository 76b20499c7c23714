#include "surgsync/online/synced_publisher.h"

#include "surgsync/online/latency_stats.h"
#include "surgsync/online/synced_frame.h"
#include "surgsync/recorder/time_units.h"

namespace surgsync {
namespace online {

SyncedPublisher::SyncedPublisher(ros::NodeHandle& private_nh, std::vector<recorder::StreamSpec> streams,
                                 std::vector<std::string> arms, size_t queue_size)
    : streams_(std::move(streams)), arms_(std::move(arms)), queue_(queue_size) {
  // roscpp's own per-subscriber queue: as short as ours, so that a slow TCP subscriber gets the
  // newest packets (its losses show as gaps in frame_index there).
  publisher_ = private_nh.advertise<SyncedFrame>("synced", static_cast<uint32_t>(queue_size));
  thread_ = std::thread(&SyncedPublisher::run, this);
}

SyncedPublisher::~SyncedPublisher() { stop(); }

void SyncedPublisher::offer(const Packet& packet, int64_t decided_after_ns) {
  ++offered_;
  if (publisher_.getNumSubscribers() == 0) {  // nobody listens: not even queued
    std::lock_guard<std::mutex> lock(mutex_);
    ++without_subscriber_;
    return;
  }
  queue_.push(Item{packet, decided_after_ns});  // a copy shares the image buffers
}

void SyncedPublisher::stop() {
  queue_.close();
  if (thread_.joinable()) thread_.join();
}

void SyncedPublisher::run() {
  while (std::optional<Item> item = queue_.pop()) {
    if (publisher_.getNumSubscribers() == 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++without_subscriber_;
      continue;
    }
    SyncedFramePtr frame = toSyncedFrame(item->packet, streams_, arms_);
    publisher_.publish(SyncedFrameConstPtr(frame));
    const int64_t now_ns = static_cast<int64_t>(ros::Time::now().toNSec());
    std::lock_guard<std::mutex> lock(mutex_);
    ++published_;
    latency_ms_.push_back(recorder::nsToMs(now_ns - item->decided_after_ns));
  }
}

nlohmann::json SyncedPublisher::report() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"topic", publisher_.getTopic()},
          {"offered", offered_.load()},
          {"published", published_},
          {"dropped_queue_full", queue_.droppedCount()},
          {"without_subscriber", without_subscriber_},
          {"latency_ms", summaryJson(summarize(latency_ms_))}};
}

}  // namespace online
}  // namespace surgsync
