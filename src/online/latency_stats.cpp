#include "surgsync/online/latency_stats.h"

#include <algorithm>
#include <cmath>

#include "surgsync/recorder/time_units.h"

namespace surgsync {
namespace online {

namespace {

double percentile(const std::vector<double>& sorted, double fraction) {
  const double rank = fraction * static_cast<double>(sorted.size() - 1);
  const size_t low = static_cast<size_t>(std::floor(rank));
  const size_t high = std::min(low + 1, sorted.size() - 1);
  return sorted[low] + (sorted[high] - sorted[low]) * (rank - static_cast<double>(low));
}

}  // namespace

Summary summarize(std::vector<double> values) {
  Summary s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  s.count = values.size();
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(s.count);
  double squares = 0.0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(squares / static_cast<double>(s.count));
  s.median = percentile(values, 0.5);
  s.p99 = percentile(values, 0.99);
  s.max = values.back();
  return s;
}

nlohmann::json summaryJson(const Summary& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"std", s.std},
          {"median", s.median}, {"p99", s.p99}, {"max", s.max}};
}

nlohmann::json latencySummaryJson(const Summary& s) {
  if (s.count == 0) {
    return {{"count", 0}, {"mean_ms", nullptr}, {"std_ms", nullptr}, {"median_ms", nullptr},
            {"p99_ms", nullptr}, {"max_ms", nullptr}};
  }
  return {{"count", s.count}, {"mean_ms", s.mean}, {"std_ms", s.std},
          {"median_ms", s.median}, {"p99_ms", s.p99}, {"max_ms", s.max}};
}

Summary ratePerSecond(const std::vector<int64_t>& stamps_ns) {
  if (stamps_ns.size() < 2) return Summary{};
  const int64_t first = stamps_ns.front();
  const int64_t whole_seconds = (stamps_ns.back() - first) / recorder::kNsPerSec;
  if (whole_seconds < 1) return Summary{};
  std::vector<double> counts(static_cast<size_t>(whole_seconds), 0.0);
  for (int64_t stamp : stamps_ns) {
    const int64_t bin = (stamp - first) / recorder::kNsPerSec;
    if (bin < whole_seconds) counts[static_cast<size_t>(bin)] += 1.0;
  }
  return summarize(counts);
}

}  // namespace online
}  // namespace surgsync
