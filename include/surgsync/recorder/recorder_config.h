// Configuration shared by the online recorder and the offline raw logger: which streams, where to
// write, the clip's meta data, calibration sources and when to stop. Read once, from the node's
// private namespace, by readRecorderConfig(); every parameter has its default in
// config/recorder.yaml.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "surgsync/recorder/camera_latency.h"
#include "surgsync/recorder/param_reader.h"
#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace recorder {

// Fields of meta_data.json (SurgSync raw clip format); an empty string is written as null.
struct MetaData {
  std::string user_id;
  std::string skill_level;                   // Expert | Intermediate | Novice | Others
  std::string case_type;                     // Clinical | Ex-vivo | ... | Others
  std::map<std::string, std::string> tools;  // PSM -> tool name
  // PSM -> tool type (a dVRK tool definition name, SURGSYNC_SIM for the simulator): where the
  // reported pose sits on the tool, for the toolbox's reproject stage; free text, not the vocabulary
  std::map<std::string, std::string> tool_types;
  std::string task;
};

struct RecorderConfig {
  StreamSelection streams;
  std::string data_root = "~/surgsync_data";  // "~" expands to $HOME
  MetaData meta;
  std::string calibration_dir;  // left.yaml, right.yaml[, side.yaml, stereo_calib_params.json]
                                // copied from here; empty: written from received camera_info
  std::string hand_eye_dir;     // every *.json copied into hand_eye_calibration/; empty: none
  double duration_s = 0.0;      // stop after this long; 0: until stopped
  double no_data_warning_s = 3.0;  // warn about a topic silent for this long after start
  std::string latency_file;        // latency_probe.py's file ("" = none)
  // Capture latency of each recorded camera ("left", "right", "side"): camera_latency.h.
  std::map<std::string, CameraLatency> camera_latency;
  // The latency to subtract from a camera's header stamps (0 for a camera not recorded).
  int64_t latencyNsOf(const std::string& camera) const {
    const auto found = camera_latency.find(camera);
    return found == camera_latency.end() ? 0 : latencyNs(found->second);
  }
};

// Checks a configuration; returns an empty string when it is valid, else a one-line reason that
// says how to fix it. Touches the file system only to read (nothing is created).
std::string validateRecorderConfig(const RecorderConfig& config);

// Reads every shared parameter from `private_nh` (defaults as in RecorderConfig), normalizes
// (expands "~", splits list strings) and validates. On failure returns false with the reason.
bool readRecorderConfig(const ros::NodeHandle& private_nh, RecorderConfig* config,
                        std::string* error);
// The same from any parameter source (ParamReader; tests read config/recorder.yaml through it).
bool readRecorderConfig(ParamReader& params, RecorderConfig* config, std::string* error);

// "a b,c" -> {"a", "b", "c"}: the dVRK interface's one list splitting (dvrk/interface.h).
using dvrk::splitList;
// "~/x" -> "$HOME/x".
std::string expandHome(const std::string& path);
// True when `path` could be created or written: an existing writable directory, or a missing
// path whose nearest existing ancestor is a writable directory.
bool isWritableOrCreatable(const std::string& path, std::string* reason);

}  // namespace recorder
}  // namespace surgsync
