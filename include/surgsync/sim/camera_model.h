// Pinhole camera with plumb_bob distortion, and the simulator's calibration files:
// ROS camera_info YAML + R_stereo/T_stereo (the camera's pose relative to the left endoscope
// camera, OpenCV convention X_cam = R_stereo * X_left + T_stereo) and the dVRK hand-eye JSON
// (camera <- PSM base). src/surgsync/sim/ground_truth.py reads the same files the same way.
#pragma once
#include <array>
#include <optional>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraModel {
  std::string camera_name;
  int width_px = 0;
  int height_px = 0;
  cv::Matx33d camera_matrix = cv::Matx33d::eye();
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3
  cv::Matx33d rectification = cv::Matx33d::eye();
  cv::Matx34d projection = cv::Matx34d::eye();
  cv::Matx33d rotation_from_left = cv::Matx33d::eye();  // R_stereo
  cv::Vec3d translation_from_left_m{0, 0, 0};           // T_stereo

  // The same camera at another resolution (intrinsics scaled per axis).
  CameraModel scaledTo(int width_px, int height_px) const;
  // Pixel of a point given in this camera's frame (metres); nullopt when not in front of it.
  std::optional<cv::Point2d> project(const cv::Vec3d& point_camera_m) const;
  // The 4x4 transform camera <- left endoscope camera.
  cv::Matx44d cameraFromLeft() const;
};

CameraModel loadCameraCalibration(const std::string& yaml_path);
// camera <- PSM base from `<PSM>-registration-open-cv.json`; accepts the bare fragment too.
cv::Matx44d loadHandEye(const std::string& json_path);
std::string handEyeOpenCvPath(const std::string& hand_eye_dir, const std::string& arm_name);
// Accepts a plain path or gscam-style "file://" URL.
std::string pathFromUrl(const std::string& url_or_path);

cv::Vec3d transformPoint(const cv::Matx44d& transform, const Vec3& point);

}  // namespace sim
}  // namespace surgsync
