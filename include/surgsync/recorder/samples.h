// Plain sample types the recorders work with: no ROS types, int64 nanosecond stamps.
// Every sample carries two clocks: stamp_ns (the message's header stamp, the clock that matching
// uses) and receive_ns (ROS time when the subscriber received it; used for latency diagnostics).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <opencv2/core.hpp>

namespace surgsync {
namespace recorder {

struct JointStateData {
  std::vector<std::string> name;
  std::vector<double> position;  // rad or m
  std::vector<double> velocity;
  std::vector<double> effort;
};

// A Cartesian pose: position in metres, orientation quaternion x, y, z, w.
struct PoseData {
  std::array<double, 3> position{{0.0, 0.0, 0.0}};
  std::array<double, 4> orientation{{0.0, 0.0, 0.0, 1.0}};
};

// A twist: linear m/s, angular rad/s.
struct TwistData {
  std::array<double, 3> linear{{0.0, 0.0, 0.0}};
  std::array<double, 3> angular{{0.0, 0.0, 0.0}};
};

struct KinematicSample {
  int64_t stamp_ns = 0;
  int64_t receive_ns = 0;
  std::variant<JointStateData, PoseData, TwistData> data;
};

// One camera frame in one of two forms:
// - raw: `bgr` is 8-bit 3-channel BGR, possibly pointing into the received message's buffer;
// - compressed (a sensor_msgs/CompressedImage, JPEG): `jpeg_data`/`jpeg_size` point into the
//   received message's bytes (no copy) and `bgr` stays empty until someone decodes it
//   (decodeToBgr() in surgsync/recorder/jpeg.h).
// `owner` keeps the message buffer alive for as long as the frame is. width/height are known in
// both forms (a compressed frame's come from its JPEG header, without decoding).
struct ImageFrame {
  int64_t stamp_ns = 0;
  int64_t receive_ns = 0;
  std::string frame_id;
  cv::Mat bgr;
  const uint8_t* jpeg_data = nullptr;
  size_t jpeg_size = 0;
  int width = 0;
  int height = 0;
  int64_t latency_ns = 0;  // the camera latency already subtracted: header stamp = stamp + latency
  std::shared_ptr<const void> owner;

  bool isCompressed() const { return jpeg_data != nullptr; }
  // The frame's size: bgr's when it has pixels, else the JPEG header's.
  cv::Size size() const { return bgr.empty() ? cv::Size(width, height) : bgr.size(); }
};

// The latched contact state of one PSM: holds from stamp_ns until the next sample.
struct ContactSample {
  int64_t stamp_ns = 0;
  int64_t receive_ns = 0;
  bool in_contact = false;
};

// The content of a sensor_msgs/CameraInfo, as the calibration YAML needs it.
struct CameraCalibration {
  std::string camera_name;
  std::string frame_id;
  int width = 0;
  int height = 0;
  std::string distortion_model;
  std::vector<double> D;
  std::array<double, 9> K{};
  std::array<double, 9> R{};
  std::array<double, 12> P{};
};

// Any sample, for code that stores streams of different kinds side by side.
using Sample = std::variant<KinematicSample, ImageFrame, ContactSample>;

int64_t stampOf(const Sample& sample);
int64_t receiveTimeOf(const Sample& sample);

}  // namespace recorder
}  // namespace surgsync
