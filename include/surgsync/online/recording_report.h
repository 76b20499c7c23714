// The latency part of the recording report, computed from what was written (pure).
// Latency of a topic in a frame = |stamp of its matched sample - left image stamp| in ms, as the
// SurgSync paper defines it; held streams (contact) are left out, as in the paper.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace online {

struct FrameStamps {
  int64_t reference_ns = 0;
  std::vector<int64_t> stamps_ns;  // by stream index; 0 = absent
};

// {"per_topic": {stream id: summary}, "all_topics": summary}, summaries as latencySummaryJson.
nlohmann::json latencyReport(const std::vector<recorder::StreamSpec>& streams,
                             const std::vector<FrameStamps>& frames);

}  // namespace online
}  // namespace surgsync
