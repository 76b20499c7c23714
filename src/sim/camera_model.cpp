#include "surgsync/sim/camera_model.h"

#include <fstream>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

namespace surgsync {
namespace sim {
namespace {

template <int Rows, int Cols>
cv::Matx<double, Rows, Cols> yamlMatrix(const YAML::Node& root, const std::string& key,
                                        const std::string& path) {
  const YAML::Node node = root[key];
  if (!node || !node["data"] || node["data"].size() != Rows * Cols) {
    throw CalibrationError(path + ": '" + key + "' must be a " + std::to_string(Rows) + "x" +
                           std::to_string(Cols) + " matrix {rows, cols, data}");
  }
  cv::Matx<double, Rows, Cols> m;
  for (int i = 0; i < Rows * Cols; ++i) m.val[i] = node["data"][i].as<double>();
  return m;
}

}  // namespace

CameraModel CameraModel::scaledTo(int new_width_px, int new_height_px) const {
  CameraModel scaled = *this;
  const double sx = static_cast<double>(new_width_px) / width_px;
  const double sy = static_cast<double>(new_height_px) / height_px;
  scaled.width_px = new_width_px;
  scaled.height_px = new_height_px;
  for (int c = 0; c < 3; ++c) {
    scaled.camera_matrix(0, c) *= sx;
    scaled.camera_matrix(1, c) *= sy;
  }
  for (int c = 0; c < 4; ++c) {
    scaled.projection(0, c) *= sx;
    scaled.projection(1, c) *= sy;
  }
  return scaled;
}

std::optional<cv::Point2d> CameraModel::project(const cv::Vec3d& p) const {
  if (p[2] <= 1e-4) return std::nullopt;
  const double x = p[0] / p[2];
  const double y = p[1] / p[2];
  const double r2 = x * x + y * y;
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  const cv::Matx33d& k = camera_matrix;
  return cv::Point2d(k(0, 0) * xd + k(0, 1) * yd + k(0, 2), k(1, 1) * yd + k(1, 2));
}

cv::Matx44d CameraModel::cameraFromLeft() const {
  cv::Matx44d t = cv::Matx44d::eye();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t(r, c) = rotation_from_left(r, c);
    t(r, 3) = translation_from_left_m[r];
  }
  return t;
}

CameraModel loadCameraCalibration(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& err) {
    throw CalibrationError(yaml_path + ": cannot read camera calibration (" + err.what() + ")");
  }
  CameraModel model;
  try {
    model.camera_name = root["camera_name"] ? root["camera_name"].as<std::string>() : "";
    if (!root["image_width"] || !root["image_height"]) {
      throw CalibrationError(yaml_path + ": image_width and image_height are required");
    }
    model.width_px = root["image_width"].as<int>();
    model.height_px = root["image_height"].as<int>();
    model.camera_matrix = yamlMatrix<3, 3>(root, "camera_matrix", yaml_path);
    const cv::Matx<double, 1, 5> d = yamlMatrix<1, 5>(root, "distortion_coefficients", yaml_path);
    for (int i = 0; i < 5; ++i) model.distortion[i] = d(0, i);
    model.rectification = yamlMatrix<3, 3>(root, "rectification_matrix", yaml_path);
    model.projection = yamlMatrix<3, 4>(root, "projection_matrix", yaml_path);
    model.rotation_from_left = yamlMatrix<3, 3>(root, "R_stereo", yaml_path);
    const cv::Matx<double, 3, 1> t = yamlMatrix<3, 1>(root, "T_stereo", yaml_path);
    model.translation_from_left_m = cv::Vec3d(t(0), t(1), t(2));
  } catch (const YAML::Exception& err) {
    throw CalibrationError(yaml_path + ": malformed camera calibration (" + err.what() + ")");
  }
  if (model.width_px <= 0 || model.height_px <= 0) {
    throw CalibrationError(yaml_path + ": image size must be positive");
  }
  return model;
}

cv::Matx44d loadHandEye(const std::string& json_path) {
  std::ifstream file(json_path);
  if (!file) throw CalibrationError(json_path + ": cannot open hand-eye file");
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  // Some real registration files are the bare `"base-frame": {...}` fragment.
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] != '{') text = "{" + text + "}";
  cv::Matx44d transform;
  try {
    const nlohmann::json root = nlohmann::json::parse(text);
    const nlohmann::json& rows = root.at("base-frame").at("transform");
    if (rows.size() != 4) throw CalibrationError(json_path + ": transform must be 4x4");
    for (int r = 0; r < 4; ++r) {
      if (rows[r].size() != 4) throw CalibrationError(json_path + ": transform must be 4x4");
      for (int c = 0; c < 4; ++c) transform(r, c) = rows[r][c].get<double>();
    }
  } catch (const nlohmann::json::exception& err) {
    throw CalibrationError(json_path + ": malformed hand-eye file (" + err.what() + ")");
  }
  return transform;
}

std::string handEyeOpenCvPath(const std::string& hand_eye_dir, const std::string& arm_name) {
  return hand_eye_dir + "/" + arm_name + "-registration-open-cv.json";
}

std::string pathFromUrl(const std::string& url_or_path) {
  const std::string prefix = "file://";
  if (url_or_path.compare(0, prefix.size(), prefix) == 0) return url_or_path.substr(prefix.size());
  return url_or_path;
}

cv::Vec3d transformPoint(const cv::Matx44d& t, const Vec3& p) {
  return cv::Vec3d(t(0, 0) * p[0] + t(0, 1) * p[1] + t(0, 2) * p[2] + t(0, 3),
                   t(1, 0) * p[0] + t(1, 1) * p[1] + t(1, 2) * p[2] + t(1, 3),
                   t(2, 0) * p[0] + t(2, 1) * p[1] + t(2, 2) * p[2] + t(2, 3));
}

}  // namespace sim
}  // namespace surgsync
