// Subscribes (at start, never lazily) to every stream of a recording and delivers plain samples.
// Callbacks run on the ROS spinner threads, possibly several at once: they must be thread-safe and
// must not block (hand the sample over and return). A bgr8 image is not copied: the ImageFrame
// holds the message's pointer (in a nodelet manager, the publisher's own buffer). A compressed
// camera (StreamSpec::image_transport) is subscribed as sensor_msgs/CompressedImage and delivered
// undecoded (the frame points at the message's JPEG bytes).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <ros/ros.h>

#include "surgsync/recorder/samples.h"
#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace recorder {

struct SubscriberCallbacks {
  std::function<void(const StreamSpec&, KinematicSample&&)> on_kinematic;
  std::function<void(const StreamSpec&, ImageFrame&&)> on_image;
  std::function<void(const StreamSpec&, ContactSample&&)> on_contact;
  // Every received camera_info of a camera stream (the recorder keeps the latest).
  std::function<void(const StreamSpec&, const CameraCalibration&)> on_camera_info;
};

class SubscriberSet {
 public:
  // Images waiting per camera in the subscriber queue by default (the oldest is dropped by roscpp
  // when it is full): enough for a brief stall, few because a 1080p frame is 6 MB.
  static constexpr uint32_t kDefaultImageQueue = 8;

  SubscriberSet(ros::NodeHandle nh, std::vector<StreamSpec> streams, SubscriberCallbacks callbacks,
                uint32_t image_queue_size = kDefaultImageQueue);
  ~SubscriberSet();

  // Subscribes to every stream (and each camera's camera_info) and arms a one-shot check that
  // warns, once per topic and naming it, about each topic that received nothing after
  // `no_data_warning_s`.
  void start(double no_data_warning_s);
  // Unsubscribes; no callback runs after this returns.
  void shutdown();

  const std::vector<StreamSpec>& streams() const { return streams_; }
  uint64_t messageCount(int stream_index) const;
  uint64_t cameraInfoCount(int stream_index) const;
  // Messages that could not be converted (bad encoding, PNG or non-JPEG compressed image, unknown
  // *_cp type, empty Joy).
  uint64_t rejectedCount(int stream_index) const;
  // Topics (image and camera_info) that have received nothing so far.
  std::vector<std::string> silentTopics() const;

 private:
  struct Counters;
  void subscribeStream(const StreamSpec& spec);
  // One per kind that needs more than a plain callback (type check, transports, camera_info).
  void subscribePose(const StreamSpec& spec);
  void subscribeImage(const StreamSpec& spec);
  void subscribeContact(const StreamSpec& spec);
  // Counts a message that could not be converted and says why (throttled).
  std::function<void(const std::string&)> rejecter(const StreamSpec& spec);
  void warnSilentTopics();

  ros::NodeHandle nh_;
  std::vector<StreamSpec> streams_;
  SubscriberCallbacks callbacks_;
  uint32_t image_queue_size_;
  std::unique_ptr<Counters[]> counters_;
  std::vector<ros::Subscriber> subscribers_;
  ros::WallTimer silence_timer_;
};

}  // namespace recorder
}  // namespace surgsync
