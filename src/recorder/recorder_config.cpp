#include "surgsync/recorder/recorder_config.h"

#include "surgsync/recorder/calibration_io.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace surgsync {
namespace recorder {

namespace {

// Released vocabularies of meta_data.json (the public SurgSync toolbox's raw clip format).
const std::vector<std::string> kSkillLevels = {"Expert", "Intermediate", "Novice", "Others"};
const std::vector<std::string> kCaseTypes = {"Clinical",           "Ex-vivo",
                                             "Table-Top Phantom",  "Digital Simulation",
                                             "Physical Simulation", "Others"};
const std::vector<std::string> kTools = {"Large_Needle_Driver", "Prograsp_Forceps",
                                         "Maryland_Bipolar_Forceps", "Curved_Scissors", "Others"};

bool contains(const std::vector<std::string>& list, const std::string& value) {
  return std::find(list.begin(), list.end(), value) != list.end();
}

std::string joined(const std::vector<std::string>& list) {
  std::string out;
  for (const auto& item : list) out += (out.empty() ? "" : " | ") + item;
  return out;
}

// A list parameter given either as a YAML list or as one "a b,c" string (roslaunch args).
std::vector<std::string> readListParam(ParamReader& params, const std::string& name,
                                       const std::vector<std::string>& fallback) {
  XmlRpc::XmlRpcValue listed;
  listed.setSize(static_cast<int>(fallback.size()));
  for (size_t i = 0; i < fallback.size(); ++i) listed[static_cast<int>(i)] = fallback[i];
  params.noteDefault(name, listed);
  XmlRpc::XmlRpcValue value;
  if (!params.get(name, &value)) return fallback;
  std::vector<std::string> out;
  if (value.getType() == XmlRpc::XmlRpcValue::TypeArray) {
    for (int i = 0; i < value.size(); ++i) {
      if (value[i].getType() == XmlRpc::XmlRpcValue::TypeString) {
        out.push_back(static_cast<std::string>(value[i]));
      }
    }
    return out;
  }
  if (value.getType() == XmlRpc::XmlRpcValue::TypeString) {
    return splitList(static_cast<std::string>(value));
  }
  return fallback;
}

// A text parameter; an integer is accepted too (roslaunch turns value="7" into an int).
std::string readTextParam(ParamReader& params, const std::string& name,
                          const std::string& fallback) {
  params.noteDefault(name, XmlRpc::XmlRpcValue(fallback));
  XmlRpc::XmlRpcValue value;
  if (!params.get(name, &value)) return fallback;
  if (value.getType() == XmlRpc::XmlRpcValue::TypeString) return static_cast<std::string>(value);
  if (value.getType() == XmlRpc::XmlRpcValue::TypeInt) return std::to_string(static_cast<int>(value));
  return fallback;
}

// `tools` / `tool_types` as a dict {PSM1: name} or a string "PSM1:name PSM2:name".
std::map<std::string, std::string> readToolsParam(ParamReader& params, const std::string& name,
                                                  std::string* error) {
  std::map<std::string, std::string> tools;
  params.noteDefault(name, XmlRpc::XmlRpcValue(std::string()));  // none
  XmlRpc::XmlRpcValue value;
  if (!params.get(name, &value)) return tools;
  if (value.getType() == XmlRpc::XmlRpcValue::TypeStruct) {
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (it->second.getType() == XmlRpc::XmlRpcValue::TypeString) {
        tools[it->first] = static_cast<std::string>(it->second);
      }
    }
    return tools;
  }
  if (value.getType() == XmlRpc::XmlRpcValue::TypeString) {
    for (const std::string& item : splitList(static_cast<std::string>(value))) {
      const auto colon = item.find(':');
      if (colon == std::string::npos) {
        *error = "~" + name + " entry '" + item + "' is not PSM:tool (e.g. PSM1:Large_Needle_Driver)";
        return tools;
      }
      tools[item.substr(0, colon)] = item.substr(colon + 1);
    }
  }
  return tools;
}

}  // namespace

std::string expandHome(const std::string& path) {
  if (path == "~" || path.rfind("~/", 0) == 0) {
    const char* home = std::getenv("HOME");
    return std::string(home ? home : "") + path.substr(1);
  }
  return path;
}

bool isWritableOrCreatable(const std::string& path, std::string* reason) {
  std::error_code ec;
  fs::path probe = fs::absolute(path, ec);
  while (!probe.empty() && !fs::exists(probe, ec)) {
    if (probe == probe.parent_path()) break;
    probe = probe.parent_path();
  }
  if (!fs::is_directory(probe, ec)) {
    *reason = probe.string() + " is not a directory";
    return false;
  }
  if (access(probe.c_str(), W_OK | X_OK) != 0) {
    *reason = probe.string() + " is not writable";
    return false;
  }
  return true;
}

std::string validateRecorderConfig(const RecorderConfig& config) {
  const StreamSelection& s = config.streams;
  if (s.arms.empty()) return "~arms is empty: name at least one of " + joined(knownArms());
  for (const std::string& arm : s.arms) {
    if (!isKnownArm(arm)) {
      return "unknown arm '" + arm + "' in ~arms; known arms: " + joined(knownArms());
    }
    if (std::count(s.arms.begin(), s.arms.end(), arm) > 1) {
      return "arm '" + arm + "' appears twice in ~arms";
    }
  }
  for (const std::string& arm : s.contact_arms) {
    if (!isPsm(arm) || !contains(s.arms, arm)) {
      return "~contact_arms entry '" + arm + "' is not one of the recorded PSMs in ~arms";
    }
  }
  if (s.camera_ns.empty()) return "~camera_ns is empty: give the stereo rig namespace (/endoscope)";
  if (s.side_camera && s.side_ns.empty()) return "~side_ns is empty while ~side_camera is true";
  if (config.data_root.empty()) return "~data_root is empty";
  std::string reason;
  if (!isWritableOrCreatable(config.data_root, &reason)) {
    return "~data_root '" + config.data_root + "' cannot be written: " + reason;
  }
  if (config.duration_s < 0.0) return "~duration_s must be >= 0 s (0: record until stopped)";
  if (config.no_data_warning_s <= 0.0) return "~no_data_warning_s must be > 0 s";
  const MetaData& m = config.meta;
  if (!m.skill_level.empty() && !contains(kSkillLevels, m.skill_level)) {
    return "~skill_level '" + m.skill_level + "' is not one of " + joined(kSkillLevels);
  }
  if (!m.case_type.empty() && !contains(kCaseTypes, m.case_type)) {
    return "~case_type '" + m.case_type + "' is not one of " + joined(kCaseTypes);
  }
  for (const auto& [arm, tool] : m.tools) {
    if (!isPsm(arm)) return "~tools names '" + arm + "', which is not a PSM";
    if (!contains(kTools, tool)) {
      return "~tools: '" + tool + "' for " + arm + " is not one of " + joined(kTools);
    }
  }
  for (const auto& [arm, tool_type] : m.tool_types) {
    if (!isPsm(arm)) return "~tool_types names '" + arm + "', which is not a PSM";
  }
  std::error_code ec;
  if (!config.calibration_dir.empty()) {
    std::vector<std::string> needed = {"left.yaml"};
    if (!s.mono) needed.push_back("right.yaml");
    for (const std::string& name : needed) {
      const std::string file = (fs::path(config.calibration_dir) / name).string();
      if (!fs::is_regular_file(file, ec)) {
        return "~calibration_dir '" + config.calibration_dir + "' has no " + name +
               " (leave it empty to write the calibration from camera_info)";
      }
      const std::string problem = checkCameraYamlFile(file);
      if (!problem.empty()) return "~calibration_dir: " + problem;
    }
  }
  if (!config.hand_eye_dir.empty() && !fs::is_directory(config.hand_eye_dir, ec)) {
    return "~hand_eye_dir '" + config.hand_eye_dir + "' is not a directory";
  }
  return "";
}

bool readRecorderConfig(const ros::NodeHandle& private_nh, RecorderConfig* config, std::string* error) {
  ParamReader params(private_nh);
  return readRecorderConfig(params, config, error);
}

bool readRecorderConfig(ParamReader& nh, RecorderConfig* config, std::string* error) {
  RecorderConfig c;
  StreamSelection& s = c.streams;
  s.arms = readListParam(nh, "arms", s.arms);
  nh.param("camera_ns", &s.camera_ns);
  nh.param("mono", &s.mono);
  nh.param("side_camera", &s.side_camera);
  nh.param("side_ns", &s.side_ns);
  // Default: every recorded PSM has a contact sensor publishing /<PSM>/contact.
  std::vector<std::string> default_contact;
  for (const std::string& arm : s.arms) {
    if (isPsm(arm)) default_contact.push_back(arm);
  }
  bool contact = true;
  nh.param("contact", &contact);
  if (contact) {
    s.contact_arms = readListParam(nh, "contact_arms", {});
    if (s.contact_arms.empty()) s.contact_arms = default_contact;
  }
  // One transport for every camera; the side camera may differ (e.g. an MJPEG grabber endoscope
  // beside a raw USB side camera): "" keeps image_transport's.
  std::string transport = imageTransportName(s.image_transport);
  nh.param("image_transport", &transport);
  if (!parseImageTransport(transport, &s.image_transport)) {
    *error = "~image_transport '" + transport + "' is unknown: use raw (sensor_msgs/Image on "
             "<camera>/image_raw) or compressed (JPEG sensor_msgs/CompressedImage on "
             "<camera>/image_raw/compressed)";
    return false;
  }
  std::string side_transport;
  nh.param("side_image_transport", &side_transport);
  s.side_image_transport = s.image_transport;
  if (!side_transport.empty() && !parseImageTransport(side_transport, &s.side_image_transport)) {
    *error = "~side_image_transport '" + side_transport + "' is unknown: use raw, compressed or "
             "\"\" (as ~image_transport)";
    return false;
  }
  nh.param("data_root", &c.data_root);
  c.data_root = expandHome(c.data_root);
  c.meta.user_id = readTextParam(nh, "user_id", c.meta.user_id);
  nh.param("skill_level", &c.meta.skill_level);
  nh.param("case_type", &c.meta.case_type);
  nh.param("task", &c.meta.task);
  std::string tools_error;
  c.meta.tools = readToolsParam(nh, "tools", &tools_error);
  if (tools_error.empty()) c.meta.tool_types = readToolsParam(nh, "tool_types", &tools_error);
  if (!tools_error.empty()) {
    *error = tools_error;
    return false;
  }
  nh.param("calibration_dir", &c.calibration_dir);
  c.calibration_dir = expandHome(c.calibration_dir);
  nh.param("hand_eye_dir", &c.hand_eye_dir);
  c.hand_eye_dir = expandHome(c.hand_eye_dir);
  nh.param("duration_s", &c.duration_s, "duration");
  nh.param("no_data_warning_s", &c.no_data_warning_s, "no_data_warning");
  nh.param("latency_file", &c.latency_file);
  c.latency_file = expandHome(c.latency_file);
  // Every camera's is read (and listed in the reader's defaults); only the recorded ones are used.
  std::map<std::string, double> all_latencies;
  for (const CameraRow& row : cameraTable()) {
    double latency_ms = 0.0;
    nh.param(std::string(row.name) + "_latency_ms", &latency_ms);
    all_latencies[row.name] = latency_ms;
  }
  std::map<std::string, double> latency_params;
  for (const StreamSpec& spec : buildStreams(c.streams)) {
    if (spec.camera_row) latency_params[spec.id] = all_latencies[spec.id];
  }
  if (!resolveCameraLatencies(latency_params, c.latency_file, &c.camera_latency, error)) return false;
  *error = validateRecorderConfig(c);
  if (!error->empty()) return false;
  *config = c;
  return true;
}

}  // namespace recorder
}  // namespace surgsync
