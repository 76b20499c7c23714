// Builders of the raw clip's per-frame JSON (SurgSync raw clip format, online) from a packet.
// Pure functions: no I/O. Field names follow the format exactly; every float is finite.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surgsync/online/packet.h"
#include "surgsync/stamp_json.h"
#include "surgsync/recorder/recorder_config.h"
#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace online {

// Counts values that were not finite (NaN/Inf from the robot) and were written as 0.
struct NonFiniteCounter {
  uint64_t count = 0;
};

// {"sec": s, "nsec": ns}: the one stamp JSON form (surgsync/stamp_json.h).
using surgsync::stampJson;

// kinematic/<ARM>/<i>.json: [{"arm": {...}, "jaw": {...}, "measured_frequency": Hz}]
nlohmann::json kinematicJson(const std::string& arm, const std::vector<recorder::StreamSpec>& streams,
                             const Packet& packet, NonFiniteCounter* non_finite);

// time_syn/<i>.json: header stamps of everything in the frame, plus surgsync's own keys
// "contact_stamps" (arm -> stamp of the held state) and "receive_ns" (stream id -> arrival).
nlohmann::json timeSynJson(const std::vector<recorder::StreamSpec>& streams, const Packet& packet);

// annotation/contact_detection/<i>.json: {"PSM1": 0|1, "PSM2": 0|1} (+ PSM3 when it has a sensor);
// a PSM without a sensor, or whose state is absent, is 0.
nlohmann::json contactJson(const std::vector<recorder::StreamSpec>& streams, const Packet& packet);

nlohmann::json nullPhaseJson();  // {"phase": null}
nlohmann::json nullStepJson();   // {"step": null}


}  // namespace online
}  // namespace surgsync
