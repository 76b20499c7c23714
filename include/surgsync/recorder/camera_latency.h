// Each camera's capture latency: header stamp minus the time the frame was really taken (a frame
// grabber stamps on arrival, tens of ms after exposure). The online recorder matches on
// stamp - latency; the raw logger keeps raw stamps and records the latency for detached_match.py.
// Sources, in order: the camera's entry in ~latency_file (written by latency_probe.py:
// {camera: {"latency_ms", "std_ms", "p99_ms", "n"}}), else ~<camera>_latency_ms when non-zero,
// else 0 ms, "uncalibrated" (said loudly in the log and the report).
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace surgsync {
namespace recorder {

constexpr const char* kLatencyUncalibrated = "uncalibrated";
constexpr double kMaxCameraLatencyMs = 2000.0;  // the clip format's stamp window is +-2.1 s

struct CameraLatency {
  double latency_ms = 0.0;
  std::string source = kLatencyUncalibrated;  // "latency_file <path>", "parameter", uncalibrated
};

// latency_probe.py's file -> camera -> latency_ms. False with a one-line reason naming the file.
bool readLatencyFile(const std::string& path, std::map<std::string, double>* out,
                     std::string* error);

// The latency of each of `cameras` from the parameters (camera -> ms) and the file ("" = none).
// False with a one-line reason: a bad file, a non-finite value or one beyond kMaxCameraLatencyMs.
bool resolveCameraLatencies(const std::map<std::string, double>& parameter_ms,
                            const std::string& latency_file,
                            std::map<std::string, CameraLatency>* out, std::string* error);

// ms -> the integer ns subtracted from header stamps.
int64_t latencyNs(const CameraLatency& latency);

// {camera: {"latency_ms", "source"}} for the recording reports.
nlohmann::json cameraLatencyJson(const std::map<std::string, CameraLatency>& latencies);

// "" when every camera is calibrated, else the warning both recorders log at start.
std::string uncalibratedWarning(const std::map<std::string, CameraLatency>& latencies);

}  // namespace recorder
}  // namespace surgsync
