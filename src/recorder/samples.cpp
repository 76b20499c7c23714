#include "surgsync/recorder/samples.h"

namespace surgsync {
namespace recorder {

int64_t stampOf(const Sample& sample) {
  return std::visit([](const auto& s) { return s.stamp_ns; }, sample);
}

int64_t receiveTimeOf(const Sample& sample) {
  return std::visit([](const auto& s) { return s.receive_ns; }, sample);
}

}  // namespace recorder
}  // namespace surgsync
