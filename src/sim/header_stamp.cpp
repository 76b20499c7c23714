#include "surgsync/sim/header_stamp.h"

#include <sstream>
#include <vector>

namespace surgsync {
namespace sim {

bool typeHasHeader(const std::string& message_definition) {
  std::istringstream lines(message_definition);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#') continue;
    std::istringstream words(line.substr(start));
    std::string type, name;
    words >> type >> name;
    return (type == "Header" || type == "std_msgs/Header") && name == "header";
  }
  return false;
}

std::optional<int64_t> headerStampNs(const topic_tools::ShapeShifter& message) {
  if (!typeHasHeader(message.getMessageDefinition()) || message.size() < 12) return std::nullopt;
  // ShapeShifter only hands out a full copy; reuse one buffer per thread (frames are megabytes).
  thread_local std::vector<uint8_t> bytes;
  bytes.resize(message.size());
  ros::serialization::OStream stream(bytes.data(), static_cast<uint32_t>(bytes.size()));
  message.write(stream);
  uint32_t sec = 0, nsec = 0;
  for (int i = 0; i < 4; ++i) {
    sec |= static_cast<uint32_t>(bytes[4 + i]) << (8 * i);
    nsec |= static_cast<uint32_t>(bytes[8 + i]) << (8 * i);
  }
  return static_cast<int64_t>(sec) * 1'000'000'000 + nsec;
}

}  // namespace sim
}  // namespace surgsync
