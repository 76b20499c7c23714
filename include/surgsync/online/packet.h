// One synchronized packet: the left image and, per stream, the sample matched to it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace online {

struct Packet {
  uint64_t seq = 0;          // admission order = reference stamp order; provisional frame index
  int64_t reference_ns = 0;  // header stamp of the left image
  std::vector<std::optional<recorder::Sample>> samples;  // by stream index; [0] the left image
  std::map<std::string, double> measured_frequency_hz;   // arm -> observed measured_js rate
};

}  // namespace online
}  // namespace surgsync
