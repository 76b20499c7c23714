#include "surgsync/recorder/meta_data.h"

namespace surgsync {
namespace recorder {

nlohmann::json metaDataJson(const MetaData& meta, const std::string& recorder) {
  using json = nlohmann::json;
  auto orNull = [](const std::string& text) { return text.empty() ? json(nullptr) : json(text); };
  json tools = {{"PSM1", nullptr}, {"PSM2", nullptr}};
  for (const auto& [arm, tool] : meta.tools) tools[arm] = orNull(tool);
  return {{"user_id", orNull(meta.user_id)},
          {"operator_skill_level", orNull(meta.skill_level)},
          {"case_type", orNull(meta.case_type)},
          {"tool", tools},
          {"failure", json::array()},
          {"recovery", json::array()},
          {"task", orNull(meta.task)},
          {"recorder", recorder}};
}

}  // namespace recorder
}  // namespace surgsync
