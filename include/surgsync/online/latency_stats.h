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
nlohmann::json summaryJson(const Summary& summary);

// Achieved packet rate: packets per whole second of reference time, first packet to last
// (partial last second left out). Returns mean/std over those seconds (count = seconds).
Summary ratePerSecond(const std::vector<int64_t>& reference_stamps_ns);

}  // namespace online
}  // namespace surgsync
