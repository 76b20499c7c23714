#include "surgsync/online/recording_report.h"

#include <cstdlib>

#include "surgsync/online/latency_stats.h"
#include "surgsync/recorder/time_units.h"

namespace surgsync {
namespace online {

nlohmann::json latencyReport(const std::vector<recorder::StreamSpec>& streams,
                             const std::vector<FrameStamps>& frames) {
  nlohmann::json per_topic = nlohmann::json::object();
  std::vector<double> all_ms;
  for (const recorder::StreamSpec& spec : streams) {
    if (spec.index == 0 || spec.kind == recorder::SampleKind::kContact) continue;
    std::vector<double> values_ms;
    for (const FrameStamps& frame : frames) {
      const int64_t stamp_ns = frame.stamps_ns.at(spec.index);
      if (stamp_ns == 0) continue;
      values_ms.push_back(recorder::nsToMs(std::llabs(stamp_ns - frame.reference_ns)));
    }
    all_ms.insert(all_ms.end(), values_ms.begin(), values_ms.end());
    per_topic[spec.id] = latencySummaryJson(summarize(values_ms));
  }
  return {{"per_topic", per_topic}, {"all_topics", latencySummaryJson(summarize(all_ms))}};
}

}  // namespace online
}  // namespace surgsync
