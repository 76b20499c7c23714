// Publishes every admitted packet live on ~synced (surgsync/SyncedFrame) from a thread of its own,
// through a bounded queue: a slow subscriber (or the copy of three 1080p images into a message)
// never slows matching or writing; a full queue drops its oldest packet, counted. With no
// subscriber nothing is converted. In a nodelet manager, subscribers there get the message by
// pointer (no serialization).
//
// Publication latency: from the arrival of the newest sample the policy had when it admitted the
// packet (the one whose arrival let it decide) to the publish call, in ms; and its three parts,
// to tell where a tail comes from: "decision_ms" (that arrival to the policy's decision: the
// matching thread's wake-up), "handoff_ms" (decision to this thread taking the packet) and
// "publish_ms" (conversion to SyncedFrame and the publish call).
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <ros/ros.h>

#include "surgsync/online/packet.h"
#include "surgsync/online/packet_queue.h"
#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace online {

class SyncedPublisher {
 public:
  // `realtime_priority`: SCHED_FIFO priority asked for the publishing thread (0: normal).
  SyncedPublisher(ros::NodeHandle& private_nh, std::vector<recorder::StreamSpec> streams,
                  std::vector<std::string> arms, size_t queue_size, int realtime_priority);
  ~SyncedPublisher();
  SyncedPublisher(const SyncedPublisher&) = delete;
  SyncedPublisher& operator=(const SyncedPublisher&) = delete;

  // Hands a packet over (never blocks). `decided_after_ns`: ROS time of the arrival that let the
  // policy admit it; `decided_ns`: ROS time of the decision.
  void offer(const Packet& packet, int64_t decided_after_ns, int64_t decided_ns);
  // Publishes what is queued, then stops the thread.
  void stop();
  // {"topic", "offered", "published", "dropped_queue_full", "without_subscriber",
  //  "realtime_priority" (the publishing thread's, 0 when normal), "latency_ms", "decision_ms",
  //  "handoff_ms", "publish_ms"}.
  nlohmann::json report() const;

 private:
  struct Item {
    Packet packet;
    int64_t decided_after_ns = 0;
    int64_t decided_ns = 0;
  };
  void run();

  std::vector<recorder::StreamSpec> streams_;
  std::vector<std::string> arms_;
  const int requested_realtime_priority_;
  std::atomic<int> realtime_priority_{0};
  ros::Publisher publisher_;
  PacketQueue<Item> queue_;
  std::thread thread_;
  std::atomic<uint64_t> offered_{0};
  mutable std::mutex mutex_;
  uint64_t published_ = 0;
  uint64_t without_subscriber_ = 0;
  std::vector<double> latency_ms_;
  std::vector<double> decision_ms_;
  std::vector<double> handoff_ms_;
  std::vector<double> publish_ms_;
};

}  // namespace online
}  // namespace surgsync
