#include "surgsync/recorder/camera_latency.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace surgsync {
namespace recorder {

bool readLatencyFile(const std::string& path, std::map<std::string, double>* out,
                     std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "~latency_file " + path + " cannot be read (write it with latency_probe.py)";
    return false;
  }
  nlohmann::json doc;
  try {
    in >> doc;
  } catch (const nlohmann::json::exception& err) {
    *error = "~latency_file " + path + " is not valid JSON: " + err.what();
    return false;
  }
  if (!doc.is_object()) {
    *error = "~latency_file " + path + " must be an object {camera: {\"latency_ms\": ...}}";
    return false;
  }
  out->clear();
  for (const auto& [camera, entry] : doc.items()) {
    if (!entry.is_object() || !entry.contains("latency_ms") || !entry["latency_ms"].is_number()) {
      *error = "~latency_file " + path + ": camera '" + camera + "' has no numeric latency_ms";
      return false;
    }
    (*out)[camera] = entry["latency_ms"].get<double>();
  }
  return true;
}

bool resolveCameraLatencies(const std::map<std::string, double>& parameter_ms,
                            const std::string& latency_file,
                            std::map<std::string, CameraLatency>* out, std::string* error) {
  std::map<std::string, double> from_file;
  if (!latency_file.empty() && !readLatencyFile(latency_file, &from_file, error)) return false;
  out->clear();
  for (const auto& [camera, value_ms] : parameter_ms) {
    CameraLatency latency;
    const auto file_entry = from_file.find(camera);
    if (file_entry != from_file.end()) {
      latency = {file_entry->second, "latency_file " + latency_file};
    } else if (value_ms != 0.0) {
      latency = {value_ms, "parameter"};
    }
    if (!std::isfinite(latency.latency_ms) || std::fabs(latency.latency_ms) > kMaxCameraLatencyMs) {
      std::ostringstream text;
      text << "camera " << camera << " latency " << latency.latency_ms << " ms (" << latency.source
           << ") must be a number within +-" << kMaxCameraLatencyMs << " ms";
      *error = text.str();
      return false;
    }
    (*out)[camera] = latency;
  }
  return true;
}

int64_t latencyNs(const CameraLatency& latency) {
  return static_cast<int64_t>(std::llround(latency.latency_ms * 1e6));
}

nlohmann::json cameraLatencyJson(const std::map<std::string, CameraLatency>& latencies) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [camera, latency] : latencies) {
    out[camera] = {{"latency_ms", latency.latency_ms}, {"source", latency.source}};
  }
  return out;
}

std::string uncalibratedWarning(const std::map<std::string, CameraLatency>& latencies) {
  std::string cameras;
  for (const auto& [camera, latency] : latencies) {
    if (latency.source == kLatencyUncalibrated) cameras += (cameras.empty() ? "" : ", ") + camera;
  }
  if (cameras.empty()) return "";
  return "camera latency UNCALIBRATED for " + cameras +
         ": images are matched at their header stamps (arrival), so the true synchronization error "
         "includes each camera's capture latency; measure it with `rosrun surgsync latency_probe.py` "
         "and pass ~latency_file (or ~<camera>_latency_ms)";
}

}  // namespace recorder
}  // namespace surgsync
