// The one table of per-arm dVRK topics the simulator publishes (names relative to /<ARM>/).
#pragma once
#include <array>
#include <string>

namespace surgsync {
namespace sim {

enum class ArmTopic {
  kMeasuredJs,
  kSetpointJs,
  kMeasuredCp,
  kSetpointCp,
  kLocalMeasuredCp,
  kMeasuredCv,
  kJawMeasuredJs,
  kJawSetpointJs,
};

enum class ArmTopicType { kJointState, kCartesianPose, kTwist };

struct ArmTopicSpec {
  ArmTopic topic;
  const char* name;
  ArmTopicType type;
  bool psm_only;
};

constexpr std::array<ArmTopicSpec, 8> kArmTopics{{
    {ArmTopic::kMeasuredJs, "measured_js", ArmTopicType::kJointState, false},
    {ArmTopic::kSetpointJs, "setpoint_js", ArmTopicType::kJointState, false},
    {ArmTopic::kMeasuredCp, "measured_cp", ArmTopicType::kCartesianPose, false},
    {ArmTopic::kSetpointCp, "setpoint_cp", ArmTopicType::kCartesianPose, false},
    {ArmTopic::kLocalMeasuredCp, "local/measured_cp", ArmTopicType::kCartesianPose, false},
    {ArmTopic::kMeasuredCv, "measured_cv", ArmTopicType::kTwist, false},
    {ArmTopic::kJawMeasuredJs, "jaw/measured_js", ArmTopicType::kJointState, true},
    {ArmTopic::kJawSetpointJs, "jaw/setpoint_js", ArmTopicType::kJointState, true},
}};

inline std::string contactTopic(const std::string& arm_name) {
  return "/IO/IO1/" + arm_name + "_contact";
}

}  // namespace sim
}  // namespace surgsync
