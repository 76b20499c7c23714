// meta_data.json (SurgSync raw clip format) from the recorders' launch args; both write it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "surgsync/recorder/recorder_config.h"

namespace surgsync {
namespace recorder {

// An empty string becomes null (the format allows null, never ""); failure/recovery start empty
// for the annotation GUI; `recorder` names the program and version that wrote the file.
nlohmann::json metaDataJson(const MetaData& meta, const std::string& recorder);

}  // namespace recorder
}  // namespace surgsync
