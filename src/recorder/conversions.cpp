#include "surgsync/recorder/conversions.h"

#include <algorithm>
#include <cctype>

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>

namespace surgsync {
namespace recorder {

KinematicSample fromJointState(const sensor_msgs::JointState& msg, int64_t receive_ns) {
  KinematicSample out;
  out.stamp_ns = rosTimeToNs(msg.header.stamp);
  out.receive_ns = receive_ns;
  JointStateData data;
  data.name = msg.name;
  data.position = msg.position;
  data.velocity = msg.velocity;
  data.effort = msg.effort;
  out.data = std::move(data);
  return out;
}

namespace {

PoseData poseData(double px, double py, double pz, double qx, double qy, double qz, double qw) {
  PoseData pose;
  pose.position = {{px, py, pz}};
  pose.orientation = {{qx, qy, qz, qw}};
  return pose;
}

}  // namespace

KinematicSample fromPoseStamped(const geometry_msgs::PoseStamped& msg, int64_t receive_ns) {
  KinematicSample out;
  out.stamp_ns = rosTimeToNs(msg.header.stamp);
  out.receive_ns = receive_ns;
  const auto& p = msg.pose.position;
  const auto& q = msg.pose.orientation;
  out.data = poseData(p.x, p.y, p.z, q.x, q.y, q.z, q.w);
  return out;
}

KinematicSample fromTransformStamped(const geometry_msgs::TransformStamped& msg,
                                     int64_t receive_ns) {
  KinematicSample out;
  out.stamp_ns = rosTimeToNs(msg.header.stamp);
  out.receive_ns = receive_ns;
  const auto& t = msg.transform.translation;
  const auto& q = msg.transform.rotation;
  out.data = poseData(t.x, t.y, t.z, q.x, q.y, q.z, q.w);
  return out;
}

KinematicSample fromTwistStamped(const geometry_msgs::TwistStamped& msg, int64_t receive_ns) {
  KinematicSample out;
  out.stamp_ns = rosTimeToNs(msg.header.stamp);
  out.receive_ns = receive_ns;
  TwistData twist;
  const auto& l = msg.twist.linear;
  const auto& a = msg.twist.angular;
  twist.linear = {{l.x, l.y, l.z}};
  twist.angular = {{a.x, a.y, a.z}};
  out.data = twist;
  return out;
}

bool fromContactJoy(const sensor_msgs::Joy& msg, int64_t receive_ns, ContactSample* out) {
  if (msg.buttons.empty()) return false;
  out->stamp_ns = rosTimeToNs(msg.header.stamp);
  out->receive_ns = receive_ns;
  out->in_contact = msg.buttons[0] == 1;
  return true;
}

CameraCalibration fromCameraInfo(const sensor_msgs::CameraInfo& msg) {
  CameraCalibration out;
  out.frame_id = msg.header.frame_id;
  out.camera_name = msg.header.frame_id;
  out.width = static_cast<int>(msg.width);
  out.height = static_cast<int>(msg.height);
  out.distortion_model = msg.distortion_model;
  out.D = msg.D;
  std::copy(msg.K.begin(), msg.K.end(), out.K.begin());
  std::copy(msg.R.begin(), msg.R.end(), out.R.begin());
  std::copy(msg.P.begin(), msg.P.end(), out.P.begin());
  return out;
}

bool fromImage(const sensor_msgs::ImageConstPtr& msg, int64_t receive_ns, ImageFrame* out,
               std::string* error) {
  namespace enc = sensor_msgs::image_encodings;
  const std::string& encoding = msg->encoding;
  const bool convertible = encoding == enc::BGR8 || encoding == enc::RGB8 ||
                           encoding == enc::MONO8 || encoding == enc::BGRA8 ||
                           encoding == enc::RGBA8;
  if (!convertible) {
    *error = "unsupported image encoding '" + encoding + "' (expected bgr8, rgb8 or mono8)";
    return false;
  }
  try {
    // Shares the message buffer for bgr8, converts (one copy) otherwise.
    cv_bridge::CvImageConstPtr image = cv_bridge::toCvShare(msg, enc::BGR8);
    out->stamp_ns = rosTimeToNs(msg->header.stamp);
    out->receive_ns = receive_ns;
    out->frame_id = msg->header.frame_id;
    out->bgr = image->image;
    out->jpeg_data = nullptr;
    out->jpeg_size = 0;
    out->width = image->image.cols;
    out->height = image->image.rows;
    // The deleter holds the boost pointer: the buffer lives as long as any copy of the frame.
    out->owner = std::shared_ptr<const void>(image.get(), [image](const void*) {});
  } catch (const cv_bridge::Exception& err) {
    *error = std::string("image conversion failed: ") + err.what();
    return false;
  }
  return true;
}

namespace {

// "" when `format` names JPEG data (empty: decided by the bytes), else why it is rejected.
std::string compressedFormatProblem(const std::string& format) {
  std::string lower = format;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower.find("png") != std::string::npos) {
    return "PNG-compressed image (format '" + format + "') not supported: publish JPEG "
           "(compressed_image_transport ~format jpeg) or raw images (~image_transport raw)";
  }
  if (lower.empty() || lower.find("jpeg") != std::string::npos ||
      lower.find("jpg") != std::string::npos) {
    return "";
  }
  return "unsupported compressed image format '" + format + "' (expected jpeg)";
}

}  // namespace

bool fromCompressedImage(const sensor_msgs::CompressedImageConstPtr& msg, int64_t receive_ns,
                         ImageFrame* out, std::string* error) {
  const std::string problem = compressedFormatProblem(msg->format);
  if (!problem.empty()) {
    *error = problem;
    return false;
  }
  int width = 0, height = 0;
  std::string why;
  if (!readJpegSize(msg->data.data(), msg->data.size(), &width, &height, &why)) {
    *error = "compressed image (format '" + msg->format + "', " + std::to_string(msg->data.size()) +
             " bytes): " + why;
    return false;
  }
  // Padding after the end-of-image marker (some grabbers add it) is not part of the image.
  const size_t length = jpegLengthToEndOfImage(msg->data.data(), msg->data.size());
  if (length == 0) {
    *error = "compressed image (" + std::to_string(msg->data.size()) +
             " bytes) has no JPEG end-of-image marker (cut short?)";
    return false;
  }
  out->stamp_ns = rosTimeToNs(msg->header.stamp);
  out->receive_ns = receive_ns;
  out->frame_id = msg->header.frame_id;
  out->bgr = cv::Mat();
  out->jpeg_data = msg->data.data();
  out->jpeg_size = length;
  out->width = width;
  out->height = height;
  // The deleter holds the boost pointer: the bytes live as long as any copy of the frame.
  out->owner = std::shared_ptr<const void>(msg.get(), [msg](const void*) {});
  return true;
}

}  // namespace recorder
}  // namespace surgsync
