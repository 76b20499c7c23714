#include "surgsync/recorder/meta_data.h"

namespace surgsync {
namespace recorder {

nlohmann::json metaDataJson(const MetaData& meta, const std::string& recorder) {
  using json = nlohmann::json;
  auto orNull = [](const std::string& text) { return text.empty() ? json(nullptr) : json(text); };
  json tools = {{"PSM1", nullptr}, {"PSM2", nullptr}};
  for (const auto& [arm, tool] : meta.tools) tools[arm] = orNull(tool);
  json tool_types = {{"PSM1", nullptr}, {"PSM2", nullptr}};
  for (const auto& [arm, tool_type] : meta.tool_types) tool_types[arm] = orNull(tool_type);
  return {{"user_id", orNull(meta.user_id)},
          {"operator_skill_level", orNull(meta.skill_level)},
          {"case_type", orNull(meta.case_type)},
          {"tool", tools},
          {"tool_types", tool_types},  // read by the toolbox's reproject stage (docs/toolbox.md)
          {"failure", json::array()},
          {"recovery", json::array()},
          {"task", orNull(meta.task)},
          {"recorder", recorder}};
}

}  // namespace recorder
}  // namespace surgsync
