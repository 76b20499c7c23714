// Pure conversions from ROS messages to the plain sample types (no node, no master: unit-testable).
#pragma once

#include <cstdint>
#include <string>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/TwistStamped.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/Joy.h>

#include "surgsync/ros_time.h"

#include "surgsync/recorder/jpeg.h"  // decodeToBgr(), readJpegSize()
#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace recorder {

using surgsync::rosTimeToNs;  // the one ros::Time conversion (surgsync/ros_time.h)

KinematicSample fromJointState(const sensor_msgs::JointState& msg, int64_t receive_ns);
KinematicSample fromPoseStamped(const geometry_msgs::PoseStamped& msg, int64_t receive_ns);
// Pre-2.2 dVRK publishes *_cp as TransformStamped: same content, other field names.
KinematicSample fromTransformStamped(const geometry_msgs::TransformStamped& msg,
                                     int64_t receive_ns);
KinematicSample fromTwistStamped(const geometry_msgs::TwistStamped& msg, int64_t receive_ns);
// Latched contact state (sensor_msgs/Joy, buttons[0] 1 = contact). Returns false for a message
// without buttons.
bool fromContactJoy(const sensor_msgs::Joy& msg, int64_t receive_ns, ContactSample* out);
CameraCalibration fromCameraInfo(const sensor_msgs::CameraInfo& msg);
// Converts to BGR8 (sharing the message buffer when it already is bgr8). Returns false with a
// reason in *error for an unsupported encoding.
bool fromImage(const sensor_msgs::ImageConstPtr& msg, int64_t receive_ns, ImageFrame* out,
               std::string* error);
// A JPEG sensor_msgs/CompressedImage (format "jpeg", or image_transport's "bgr8; jpeg compressed
// bgr8"; an empty format when the bytes are a JPEG) as a compressed ImageFrame: the JPEG bytes are
// not copied (the frame holds the message; jpeg_size ends at the end-of-image marker, padding
// after it left out), width/height come from the JPEG header, bgr stays empty. Returns false with
// a reason for PNG or any other format and for data that is not a complete JPEG.
bool fromCompressedImage(const sensor_msgs::CompressedImageConstPtr& msg, int64_t receive_ns,
                         ImageFrame* out, std::string* error);

}  // namespace recorder
}  // namespace surgsync
