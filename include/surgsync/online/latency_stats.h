// Summary statistics for the recording report (pure).
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

namespace surgsync {
namespace online {

struct Summary {
  uint64_t count = 0;
  double mean = 0.0;
  double std = 0.0;     // population standard deviation (numpy's default, ddof=0)
  double median = 0.0;
  double p99 = 0.0;     // linear interpolation between ranks (numpy.percentile's default)
  double max = 0.0;
};

Summary summarize(std::vector<double> values);
// {count, mean, std, median, p99, max}: a summary in any unit (the packet rate, in Hz).
nlohmann::json summaryJson(const Summary& summary);
// A latency summary of values in ms, in the one form every report uses (Python:
// surgsync.latency.summary): {count, mean_ms, std_ms, median_ms, p99_ms, max_ms}; for no values
// count 0 and null figures.
nlohmann::json latencySummaryJson(const Summary& summary);

// Achieved packet rate: packets per whole second of reference time, first packet to last
// (partial last second left out). Returns mean/std over those seconds (count = seconds).
Summary ratePerSecond(const std::vector<int64_t>& reference_stamps_ns);

}  // namespace online
}  // namespace surgsync
