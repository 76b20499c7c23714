#include "surgsync/dvrk/interface.h"

#include <algorithm>
#include <sstream>

namespace surgsync {
namespace dvrk {

const char* messageKindName(MessageKind kind) {
  switch (kind) {
    case MessageKind::kJointState: return "joint_state";
    case MessageKind::kPose: return "pose";
    case MessageKind::kTwist: return "twist";
    case MessageKind::kImage: return "image";
    case MessageKind::kContact: return "contact";
  }
  return "unknown";
}

const char* armBlockName(ArmBlock block) {
  switch (block) {
    case ArmBlock::kMeasured: return "measured_data";
    case ArmBlock::kSetpoint: return "setpoint_data";
    case ArmBlock::kJaw: return "jaw";
  }
  return "";
}

const std::array<ArmTopicRow, kArmTopicCount>& armTopicTable() {
  static const std::array<ArmTopicRow, kArmTopicCount> table = {{
      {ArmTopic::kMeasuredJs, "measured_js", MessageKind::kJointState, ArmBlock::kMeasured,
       "measured_js", "measured_js_stamp", false},
      {ArmTopic::kMeasuredCp, "measured_cp", MessageKind::kPose, ArmBlock::kMeasured, "measured_cp",
       "measured_cp_stamp", false},
      {ArmTopic::kMeasuredCv, "measured_cv", MessageKind::kTwist, ArmBlock::kMeasured, "measured_cv",
       "measured_cv_stamp", false},
      {ArmTopic::kLocalMeasuredCp, "local/measured_cp", MessageKind::kPose, ArmBlock::kMeasured,
       "local_measured_cp", "local_measured_cp_stamp", false},
      {ArmTopic::kSetpointJs, "setpoint_js", MessageKind::kJointState, ArmBlock::kSetpoint,
       "setpoint_js", "setpoint_js_stamp", false},
      {ArmTopic::kSetpointCp, "setpoint_cp", MessageKind::kPose, ArmBlock::kSetpoint, "setpoint_cp",
       "setpoint_cp_stamp", false},
      {ArmTopic::kJawMeasuredJs, "jaw/measured_js", MessageKind::kJointState, ArmBlock::kJaw,
       "measured_data", "measured_stamp", true},
      {ArmTopic::kJawSetpointJs, "jaw/setpoint_js", MessageKind::kJointState, ArmBlock::kJaw,
       "setpoint_data", "setpoint_stamp", true},
  }};
  return table;
}

const ArmTopicRow& armTopicRow(ArmTopic id) { return armTopicTable()[static_cast<size_t>(id)]; }

const std::vector<std::string>& knownArms() {
  static const std::vector<std::string> arms = {"PSM1", "PSM2", "PSM3", "ECM"};
  return arms;
}

bool isKnownArm(const std::string& arm) {
  const auto& arms = knownArms();
  return std::find(arms.begin(), arms.end(), arm) != arms.end();
}

bool isPsm(const std::string& arm) { return arm.rfind("PSM", 0) == 0 && isKnownArm(arm); }

bool armHasTopic(const std::string& arm, const ArmTopicRow& row) { return !row.psm_only || isPsm(arm); }

std::string armTopicName(const std::string& arm, const ArmTopicRow& row) {
  return joinTopic(arm, row.topic_suffix);
}

std::string flatFileStem(const std::string& stream_id) {
  std::string out = stream_id;
  std::replace(out.begin(), out.end(), '/', '_');
  return out;
}

std::string contactInputTopic(const std::string& arm) { return "/IO/IO1/" + arm + "_contact"; }

std::string contactStateTopic(const std::string& arm) { return joinTopic(arm, "contact"); }

std::vector<std::string> splitList(const std::string& text) {
  std::string spaced = text;
  std::replace(spaced.begin(), spaced.end(), ',', ' ');
  std::istringstream words(spaced);
  std::vector<std::string> out;
  std::string word;
  while (words >> word) out.push_back(word);
  return out;
}

std::string joinTopic(const std::string& ns, const std::string& name) {
  std::string out = ns;
  if (out.empty() || out.front() != '/') out.insert(out.begin(), '/');
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  if (out != "/") out += '/';
  std::string tail = name;
  while (!tail.empty() && tail.front() == '/') tail.erase(tail.begin());
  return out + tail;
}

}  // namespace dvrk
}  // namespace surgsync
