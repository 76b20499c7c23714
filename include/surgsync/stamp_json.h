// The one {"sec", "nsec"} JSON form of a stamp (raw clip time_syn, raw log start/end times).
#pragma once

#include <cstdint>

#include <nlohmann/json.hpp>

#include "surgsync/time_units.h"

namespace surgsync {

inline nlohmann::json stampJson(int64_t stamp_ns) {
  const SecNsec split = splitNs(stamp_ns);
  return {{"sec", split.sec}, {"nsec", split.nsec}};
}

// Throws nlohmann::json::exception when a key is missing or not an integer.
inline int64_t stampNsFromJson(const nlohmann::json& stamp) {
  return joinSecNsec(stamp.at("sec").get<int64_t>(), stamp.at("nsec").get<int64_t>());
}

}  // namespace surgsync
