// Small helpers shared by the simulator nodes' configure().
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <ros/ros.h>

#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

// Reads ~name with its default and writes the value back, so `rosparam get` shows what ran.
template <typename T>
T readParam(ros::NodeHandle& private_nh, const std::string& name, const T& default_value) {
  T value;
  private_nh.param<T>(name, value, default_value);
  private_nh.setParam(name, value);
  return value;
}

// "PSM1, PSM2 ECM" -> arms; nullopt (after a FATAL line naming the bad entry) on an unknown name.
std::optional<std::vector<Arm>> parseArmList(const std::string& text, const std::string& param);
// "" -> no arm; otherwise one arm name.
bool parseOptionalArm(const std::string& text, const std::string& param, std::optional<Arm>* arm);
// "package://pkg/path", "file:///path" or a plain path -> a file path ("" when the package is
// unknown).
std::string resolveUrl(const std::string& url);
// ~operator_profile and ~operator_seed (docs/skill_assessment.md); false after a FATAL line on an
// unknown profile name.
bool readOperatorProfile(ros::NodeHandle& private_nh, const char* node, OperatorProfile* profile);

}  // namespace sim
}  // namespace surgsync
