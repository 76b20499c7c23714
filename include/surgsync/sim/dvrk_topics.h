// The topics the simulated dVRK publishes for an arm, planned from the dVRK interface table
// (surgsync/dvrk/interface.h) that the recorders subscribe from: the simulator has no topic list
// of its own. No ROS: test_dvrk_interface compares this plan with the recorders' streams.
#pragma once
#include <string>
#include <vector>

#include "surgsync/dvrk/interface.h"
#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

using dvrk::ArmTopic;
using dvrk::kArmTopicCount;

struct PlannedTopic {
  std::string name;  // absolute: "/PSM1/measured_js", "/IO/IO1/PSM1_contact"
  dvrk::MessageKind kind;
  const dvrk::ArmTopicRow* row;  // the table row; nullptr for the contact input
};

// Every table row the arm has (table order), then, for a PSM, its contact digital input.
std::vector<PlannedTopic> plannedTopics(const ArmSpec& arm);

}  // namespace sim
}  // namespace surgsync
