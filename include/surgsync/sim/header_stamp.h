// Header stamp of a message received as topic_tools::ShapeShifter (any type), for tools that
// measure topics without knowing their types.
#pragma once
#include <cstdint>
#include <optional>

#include <topic_tools/shape_shifter.h>

namespace surgsync {
namespace sim {

// True when the message type starts with a std_msgs/Header (the serialized stamp is then at
// bytes 4..11: uint32 seq, uint32 sec, uint32 nsec).
bool typeHasHeader(const std::string& message_definition);
std::optional<int64_t> headerStampNs(const topic_tools::ShapeShifter& message);

}  // namespace sim
}  // namespace surgsync
