#include "surgsync/online/synced_frame.h"

#include <cstring>

#include <boost/make_shared.hpp>
#include <sensor_msgs/image_encodings.h>

#include "surgsync/recorder/conversions.h"
#include "surgsync/recorder/time_units.h"
#include "surgsync/ros_time.h"

namespace surgsync {
namespace online {

using recorder::JointStateData;
using recorder::KinematicSample;
using recorder::PoseData;
using recorder::SampleKind;
using recorder::StreamSpec;
using recorder::TwistData;

namespace {

void fillImage(const recorder::ImageFrame& frame, SyncedImage* out) {
  out->is_compressed = frame.isCompressed();
  if (frame.isCompressed()) {
    out->compressed.header.stamp = rosTimeFromNs(frame.stamp_ns);
    out->compressed.header.frame_id = frame.frame_id;
    out->compressed.format = "jpeg";
    out->compressed.data.assign(frame.jpeg_data, frame.jpeg_data + frame.jpeg_size);
    return;
  }
  sensor_msgs::Image& image = out->image;
  image.header.stamp = rosTimeFromNs(frame.stamp_ns);
  image.header.frame_id = frame.frame_id;
  image.height = static_cast<uint32_t>(frame.bgr.rows);
  image.width = static_cast<uint32_t>(frame.bgr.cols);
  image.encoding = sensor_msgs::image_encodings::BGR8;
  image.step = static_cast<uint32_t>(3 * frame.bgr.cols);
  image.data.resize(static_cast<size_t>(image.step) * image.height);
  for (int y = 0; y < frame.bgr.rows; ++y) {  // rows may be padded in the source
    std::memcpy(&image.data[static_cast<size_t>(y) * image.step], frame.bgr.ptr(y), image.step);
  }
}

void fillJoints(const JointStateData& data, int64_t stamp_ns, sensor_msgs::JointState* out) {
  out->header.stamp = rosTimeFromNs(stamp_ns);
  out->name = data.name;
  out->position = data.position;
  out->velocity = data.velocity;
  out->effort = data.effort;
}

void fillPose(const PoseData& data, int64_t stamp_ns, geometry_msgs::PoseStamped* out) {
  out->header.stamp = rosTimeFromNs(stamp_ns);
  out->pose.position.x = data.position[0];
  out->pose.position.y = data.position[1];
  out->pose.position.z = data.position[2];
  out->pose.orientation.x = data.orientation[0];
  out->pose.orientation.y = data.orientation[1];
  out->pose.orientation.z = data.orientation[2];
  out->pose.orientation.w = data.orientation[3];
}

void fillTwist(const TwistData& data, int64_t stamp_ns, geometry_msgs::TwistStamped* out) {
  out->header.stamp = rosTimeFromNs(stamp_ns);
  out->twist.linear.x = data.linear[0];
  out->twist.linear.y = data.linear[1];
  out->twist.linear.z = data.linear[2];
  out->twist.angular.x = data.angular[0];
  out->twist.angular.y = data.angular[1];
  out->twist.angular.z = data.angular[2];
}

// The ArmSample field of one row of the dVRK topic table (recorder/stream_table.cpp).
void fillArmTopic(const StreamSpec& spec, const KinematicSample& sample, ArmSample* arm) {
  const std::string suffix = spec.arm_row->topic_suffix;
  if (const auto* js = std::get_if<JointStateData>(&sample.data)) {
    sensor_msgs::JointState* target = suffix == "measured_js"       ? &arm->measured_js
                                      : suffix == "setpoint_js"     ? &arm->setpoint_js
                                      : suffix == "jaw/measured_js" ? &arm->jaw_measured_js
                                      : suffix == "jaw/setpoint_js" ? &arm->jaw_setpoint_js
                                                                    : nullptr;
    if (target) fillJoints(*js, sample.stamp_ns, target);
  } else if (const auto* pose = std::get_if<PoseData>(&sample.data)) {
    geometry_msgs::PoseStamped* target = suffix == "measured_cp"         ? &arm->measured_cp
                                         : suffix == "setpoint_cp"       ? &arm->setpoint_cp
                                         : suffix == "local/measured_cp" ? &arm->local_measured_cp
                                                                         : nullptr;
    if (target) fillPose(*pose, sample.stamp_ns, target);
  } else if (const auto* twist = std::get_if<TwistData>(&sample.data)) {
    if (suffix == "measured_cv") fillTwist(*twist, sample.stamp_ns, &arm->measured_cv);
  }
}

}  // namespace

SyncedFramePtr toSyncedFrame(const Packet& packet, const std::vector<StreamSpec>& streams,
                             const std::vector<std::string>& arms) {
  auto frame = boost::make_shared<SyncedFrame>();
  frame->header.stamp = rosTimeFromNs(packet.reference_ns);
  frame->frame_index = packet.seq;
  frame->arms.resize(arms.size());
  for (size_t a = 0; a < arms.size(); ++a) {
    frame->arms[a].arm = arms[a];
    const auto rate = packet.measured_frequency_hz.find(arms[a]);
    if (rate != packet.measured_frequency_hz.end()) frame->arms[a].measured_frequency_hz = rate->second;
  }
  for (const StreamSpec& spec : streams) {
    const auto& sample = packet.samples.at(spec.index);
    if (!sample) continue;
    const int64_t stamp_ns = recorder::stampOf(*sample);
    frame->stream_ids.push_back(spec.id);
    frame->offsets_ms.push_back(recorder::nsToMs(stamp_ns - packet.reference_ns));
    if (const auto* image = std::get_if<recorder::ImageFrame>(&*sample)) {
      if (spec.index == 0) frame->header.frame_id = image->frame_id;
      SyncedImage out;
      out.camera = spec.id;
      fillImage(*image, &out);
      frame->images.push_back(std::move(out));
    } else if (const auto* contact = std::get_if<recorder::ContactSample>(&*sample)) {
      ContactState state;
      state.arm = spec.arm;
      state.stamp = rosTimeFromNs(contact->stamp_ns);
      state.in_contact = contact->in_contact;
      frame->contacts.push_back(state);
    } else if (const auto* kin = std::get_if<KinematicSample>(&*sample)) {
      for (ArmSample& arm : frame->arms) {
        if (arm.arm == spec.arm && spec.arm_row) fillArmTopic(spec, *kin, &arm);
      }
    }
  }
  return frame;
}

}  // namespace online
}  // namespace surgsync
