#include "surgsync/recorder/subscriber_set.h"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/Joy.h>
#include <topic_tools/shape_shifter.h>

#include "surgsync/recorder/conversions.h"

namespace surgsync {
namespace recorder {

struct SubscriberSet::Counters {
  std::atomic<uint64_t> messages{0};
  std::atomic<uint64_t> camera_infos{0};
  std::atomic<uint64_t> rejected{0};
};

namespace {

// Subscriber queue lengths: 5 s of a 1 kHz dVRK stream, so that a process stalled by a loaded
// machine loses nothing (images: SubscriberSet's image_queue_size).
constexpr uint32_t kKinematicQueue = 5000;
constexpr uint32_t kSmallQueue = 10;

int64_t receiptNs(const ros::Time& receipt) { return rosTimeToNs(receipt); }

// Subscribes with a MessageEvent callback, which carries the receipt time.
template <typename M>
ros::Subscriber subscribeEvents(
    ros::NodeHandle& nh, const std::string& topic, uint32_t queue_size,
    const boost::function<void(const ros::MessageEvent<M const>&)>& callback) {
  ros::SubscribeOptions options;
  options.template initByFullCallbackType<const ros::MessageEvent<M const>&>(topic, queue_size,
                                                                            callback);
  options.transport_hints = ros::TransportHints().tcpNoDelay();
  return nh.subscribe(options);
}

}  // namespace

SubscriberSet::SubscriberSet(ros::NodeHandle nh, std::vector<StreamSpec> streams,
                             SubscriberCallbacks callbacks, uint32_t image_queue_size)
    : nh_(nh),
      streams_(std::move(streams)),
      callbacks_(std::move(callbacks)),
      image_queue_size_(image_queue_size),
      counters_(new Counters[streams_.size()]) {}

SubscriberSet::~SubscriberSet() { shutdown(); }

void SubscriberSet::start(double no_data_warning_s) {
  for (const StreamSpec& spec : streams_) subscribeStream(spec);
  silence_timer_ = nh_.createWallTimer(
      ros::WallDuration(no_data_warning_s), [this](const ros::WallTimerEvent&) { warnSilentTopics(); },
      /*oneshot=*/true);
}

void SubscriberSet::shutdown() {
  silence_timer_.stop();
  for (ros::Subscriber& sub : subscribers_) sub.shutdown();
  subscribers_.clear();
}

uint64_t SubscriberSet::messageCount(int i) const { return counters_[i].messages.load(); }
uint64_t SubscriberSet::cameraInfoCount(int i) const { return counters_[i].camera_infos.load(); }
uint64_t SubscriberSet::rejectedCount(int i) const { return counters_[i].rejected.load(); }

std::vector<std::string> SubscriberSet::silentTopics() const {
  std::vector<std::string> silent;
  for (const StreamSpec& spec : streams_) {
    if (counters_[spec.index].messages.load() == 0) silent.push_back(spec.topic);
    if (!spec.info_topic.empty() && counters_[spec.index].camera_infos.load() == 0) {
      silent.push_back(spec.info_topic);
    }
  }
  return silent;
}

void SubscriberSet::warnSilentTopics() {
  for (const std::string& topic : silentTopics()) {
    ROS_WARN("no message on %s yet: is its publisher running? (rostopic info %s)", topic.c_str(),
             topic.c_str());
  }
}

std::function<void(const std::string&)> SubscriberSet::rejecter(const StreamSpec& spec) {
  Counters& counter = counters_[spec.index];
  return [&spec, &counter](const std::string& why) {
    counter.rejected.fetch_add(1);
    ROS_WARN_THROTTLE(5.0, "%s: message ignored: %s", spec.topic.c_str(), why.c_str());
  };
}

void SubscriberSet::subscribeStream(const StreamSpec& spec) {
  Counters& counter = counters_[spec.index];
  switch (spec.kind) {
    case SampleKind::kJointState: {
      boost::function<void(const ros::MessageEvent<sensor_msgs::JointState const>&)> cb =
          [this, &spec, &counter](const ros::MessageEvent<sensor_msgs::JointState const>& event) {
            counter.messages.fetch_add(1);
            callbacks_.on_kinematic(
                spec, fromJointState(*event.getMessage(), receiptNs(event.getReceiptTime())));
          };
      subscribers_.push_back(subscribeEvents(nh_, spec.topic, kKinematicQueue, cb));
      break;
    }
    case SampleKind::kPose:
      subscribePose(spec);
      break;
    case SampleKind::kTwist: {
      boost::function<void(const ros::MessageEvent<geometry_msgs::TwistStamped const>&)> cb =
          [this, &spec,
           &counter](const ros::MessageEvent<geometry_msgs::TwistStamped const>& event) {
            counter.messages.fetch_add(1);
            callbacks_.on_kinematic(
                spec, fromTwistStamped(*event.getMessage(), receiptNs(event.getReceiptTime())));
          };
      subscribers_.push_back(subscribeEvents(nh_, spec.topic, kKinematicQueue, cb));
      break;
    }
    case SampleKind::kImage:
      subscribeImage(spec);
      break;
    case SampleKind::kContact:
      subscribeContact(spec);
      break;
  }
}

void SubscriberSet::subscribePose(const StreamSpec& spec) {
  Counters& counter = counters_[spec.index];
  const auto reject = rejecter(spec);
  // *_cp is PoseStamped since dVRK 2.2 and TransformStamped before: accept whichever the
  // publisher advertises, deciding per message on its datatype.
  boost::function<void(const ros::MessageEvent<topic_tools::ShapeShifter const>&)> cb =
      [this, &spec, &counter,
       reject](const ros::MessageEvent<topic_tools::ShapeShifter const>& event) {
        const auto& msg = event.getMessage();
        const int64_t receive_ns = receiptNs(event.getReceiptTime());
        const std::string& type = msg->getDataType();
        if (type == "geometry_msgs/PoseStamped") {
          counter.messages.fetch_add(1);
          callbacks_.on_kinematic(
              spec, fromPoseStamped(*msg->instantiate<geometry_msgs::PoseStamped>(), receive_ns));
        } else if (type == "geometry_msgs/TransformStamped") {
          counter.messages.fetch_add(1);
          callbacks_.on_kinematic(
              spec, fromTransformStamped(*msg->instantiate<geometry_msgs::TransformStamped>(),
                                         receive_ns));
        } else {
          reject("type " + type + " (expected PoseStamped or TransformStamped)");
        }
      };
  subscribers_.push_back(subscribeEvents(nh_, spec.topic, kKinematicQueue, cb));
}

void SubscriberSet::subscribeImage(const StreamSpec& spec) {
  Counters& counter = counters_[spec.index];
  const auto reject = rejecter(spec);
  if (spec.image_transport == ImageTransport::kCompressed) {
    // The frame holds the CompressedImageConstPtr and points at its JPEG bytes (no copy, no
    // decode here: whoever needs pixels decodes, on its own thread).
    boost::function<void(const ros::MessageEvent<sensor_msgs::CompressedImage const>&)> cb =
        [this, &spec, &counter,
         reject](const ros::MessageEvent<sensor_msgs::CompressedImage const>& event) {
          ImageFrame frame;
          std::string error;
          if (!fromCompressedImage(event.getMessage(), receiptNs(event.getReceiptTime()),
                                   &frame, &error)) {
            reject(error);
            return;
          }
          counter.messages.fetch_add(1);
          callbacks_.on_image(spec, std::move(frame));
        };
    subscribers_.push_back(subscribeEvents(nh_, spec.topic, image_queue_size_, cb));
  } else {
    // The event holds the ImageConstPtr; fromImage shares its buffer (no pixel copy for bgr8).
    boost::function<void(const ros::MessageEvent<sensor_msgs::Image const>&)> cb =
        [this, &spec, &counter,
         reject](const ros::MessageEvent<sensor_msgs::Image const>& event) {
          ImageFrame frame;
          std::string error;
          if (!fromImage(event.getMessage(), receiptNs(event.getReceiptTime()), &frame,
                         &error)) {
            reject(error);
            return;
          }
          counter.messages.fetch_add(1);
          callbacks_.on_image(spec, std::move(frame));
        };
    subscribers_.push_back(subscribeEvents(nh_, spec.topic, image_queue_size_, cb));
  }
  boost::function<void(const sensor_msgs::CameraInfoConstPtr&)> info_cb =
      [this, &spec, &counter](const sensor_msgs::CameraInfoConstPtr& msg) {
        counter.camera_infos.fetch_add(1);
        if (callbacks_.on_camera_info) callbacks_.on_camera_info(spec, fromCameraInfo(*msg));
      };
  subscribers_.push_back(nh_.subscribe(spec.info_topic, kSmallQueue, info_cb));
}

void SubscriberSet::subscribeContact(const StreamSpec& spec) {
  Counters& counter = counters_[spec.index];
  const auto reject = rejecter(spec);
  boost::function<void(const ros::MessageEvent<sensor_msgs::Joy const>&)> cb =
      [this, &spec, &counter, reject](const ros::MessageEvent<sensor_msgs::Joy const>& event) {
        ContactSample sample;
        if (!fromContactJoy(*event.getMessage(), receiptNs(event.getReceiptTime()), &sample)) {
          reject("Joy message without buttons");
          return;
        }
        counter.messages.fetch_add(1);
        callbacks_.on_contact(spec, std::move(sample));
      };
  subscribers_.push_back(subscribeEvents(nh_, spec.topic, kSmallQueue, cb));
}

}  // namespace recorder
}  // namespace surgsync
