// Camera calibration files of the raw clip (camera_calibration/left.yaml, right.yaml,
// stereo_calib_params.json) built from received camera_info.
#pragma once

#include <array>
#include <string>

#include <nlohmann/json.hpp>

#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace recorder {

// Pose of the right camera relative to the left (OpenCV stereoCalibrate convention:
// x_right = R * x_left + T, T in metres).
struct StereoExtrinsics {
  std::array<double, 9> R{{1, 0, 0, 0, 1, 0, 0, 0, 1}};
  std::array<double, 3> T{{0, 0, 0}};
};

// From a rectified stereo pair's camera_info: R = R_right^T * R_left, T = R_right^T * (Tx, 0, 0)
// with Tx = P_right[0][3] / P_right[0][0] (= -baseline).
StereoExtrinsics stereoFromCameraInfo(const CameraCalibration& left,
                                      const CameraCalibration& right);

// ROS camera_info YAML plus R_stereo / T_stereo (the raw clip format's calibration files).
std::string cameraCalibrationYaml(const CameraCalibration& calibration,
                                  const StereoExtrinsics& extrinsics);

// stereo_calib_params.json: cameraMatrixL/R, distCoeffsL/R, R, T, E, F, baseline_m.
nlohmann::json stereoCalibParams(const CameraCalibration& left, const CameraCalibration& right);

// "" when `path` is a camera_info YAML a clip can carry (it parses; image_width/image_height are
// positive integers; camera_matrix has 9 numbers), else a one-line reason naming the file.
std::string checkCameraYamlFile(const std::string& path);

}  // namespace recorder
}  // namespace surgsync
