#include "surgsync/recorder/calibration_io.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

namespace surgsync {
namespace recorder {

namespace {

// Shortest decimal that parses back to the same double.
std::string shortest(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

template <typename Container>
void writeMatrix(std::ostringstream& out, const std::string& name, int rows, int cols,
                 const Container& data) {
  out << name << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
  bool first = true;
  for (double value : data) {
    out << (first ? "" : ", ") << shortest(value);
    first = false;
  }
  out << "]\n";
}

cv::Matx33d matx33(const std::array<double, 9>& data) {
  return cv::Matx33d(data[0], data[1], data[2], data[3], data[4], data[5], data[6], data[7],
                     data[8]);
}

nlohmann::json rowsOf(const cv::Matx33d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

}  // namespace

StereoExtrinsics stereoFromCameraInfo(const CameraCalibration& left,
                                      const CameraCalibration& right) {
  StereoExtrinsics out;
  const cv::Matx33d r_left = matx33(left.R);
  const cv::Matx33d r_right = matx33(right.R);
  const cv::Matx33d rotation = r_right.t() * r_left;
  const double fx = right.P[0];
  const double tx = fx != 0.0 ? right.P[3] / fx : 0.0;
  const cv::Vec3d translation = r_right.t() * cv::Vec3d(tx, 0.0, 0.0);
  for (int i = 0; i < 9; ++i) out.R[i] = rotation.val[i];
  for (int i = 0; i < 3; ++i) out.T[i] = translation[i];
  return out;
}

std::string cameraCalibrationYaml(const CameraCalibration& c, const StereoExtrinsics& stereo) {
  std::ostringstream out;
  out << "image_width: " << c.width << "\n";
  out << "image_height: " << c.height << "\n";
  out << "camera_name: " << (c.camera_name.empty() ? "camera" : c.camera_name) << "\n";
  writeMatrix(out, "camera_matrix", 3, 3, c.K);
  out << "distortion_model: " << (c.distortion_model.empty() ? "plumb_bob" : c.distortion_model)
      << "\n";
  writeMatrix(out, "distortion_coefficients", 1, static_cast<int>(c.D.size()), c.D);
  writeMatrix(out, "rectification_matrix", 3, 3, c.R);
  writeMatrix(out, "projection_matrix", 3, 4, c.P);
  writeMatrix(out, "R_stereo", 3, 3, stereo.R);
  writeMatrix(out, "T_stereo", 3, 1, stereo.T);
  return out.str();
}

nlohmann::json stereoCalibParams(const CameraCalibration& left, const CameraCalibration& right) {
  const StereoExtrinsics stereo = stereoFromCameraInfo(left, right);
  const cv::Matx33d rotation = matx33(stereo.R);
  const cv::Vec3d t(stereo.T[0], stereo.T[1], stereo.T[2]);
  const cv::Matx33d t_cross(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d essential = t_cross * rotation;
  const cv::Matx33d k_left = matx33(left.K);
  const cv::Matx33d k_right = matx33(right.K);
  const cv::Matx33d fundamental = k_right.inv().t() * essential * k_left.inv();
  nlohmann::json out;
  out["cameraMatrixL"] = rowsOf(k_left);
  out["distCoeffsL"] = nlohmann::json::array({nlohmann::json(left.D)});
  out["cameraMatrixR"] = rowsOf(k_right);
  out["distCoeffsR"] = nlohmann::json::array({nlohmann::json(right.D)});
  out["R"] = rowsOf(rotation);
  out["T"] = nlohmann::json::array(
      {nlohmann::json::array({t[0]}), nlohmann::json::array({t[1]}), nlohmann::json::array({t[2]})});
  out["E"] = rowsOf(essential);
  out["F"] = rowsOf(fundamental);
  out["baseline_m"] = std::sqrt(t.dot(t));
  return out;
}

std::string checkCameraYamlFile(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    return path + " cannot be read";
  } catch (const YAML::Exception& error) {
    return path + " is not valid YAML: " + error.msg + " at line " + std::to_string(error.mark.line + 1);
  }
  try {
    if (!root.IsMap() || !root["image_width"] || !root["image_height"] ||
        root["image_width"].as<int>() <= 0 || root["image_height"].as<int>() <= 0) {
      return path + " is not a camera_info YAML: image_width and image_height must be positive integers";
    }
    const YAML::Node data = root["camera_matrix"]["data"];
    if (!data.IsSequence() || data.size() != 9) {
      return path + " is not a camera_info YAML: camera_matrix.data must hold 9 numbers";
    }
    for (const YAML::Node& value : data) value.as<double>();
  } catch (const YAML::Exception&) {
    return path + " is not a camera_info YAML: image_width, image_height and camera_matrix must be numbers";
  }
  return "";
}

}  // namespace recorder
}  // namespace surgsync
