#include "surgsync/sim/dvrk_topics.h"

namespace surgsync {
namespace sim {

std::vector<PlannedTopic> plannedTopics(const ArmSpec& arm) {
  std::vector<PlannedTopic> topics;
  for (const dvrk::ArmTopicRow& row : dvrk::armTopicTable()) {
    if (row.psm_only && !arm.is_psm) continue;
    topics.push_back({dvrk::armTopicName(arm.name, row), row.kind, &row});
  }
  if (arm.is_psm) topics.push_back({dvrk::contactInputTopic(arm.name), dvrk::MessageKind::kContact, nullptr});
  return topics;
}

}  // namespace sim
}  // namespace surgsync
