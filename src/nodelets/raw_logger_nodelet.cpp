// surgsync/RawLoggerNodelet: nodes/raw_logger.cpp in a nodelet manager (zero-copy images from a
// camera nodelet in the same manager). Parameters as the node's.
#include <pluginlib/class_list_macros.hpp>

#include "surgsync/nodelets/recorder_nodelet.h"
#include "surgsync/offline/raw_logger.h"

namespace surgsync {
namespace nodelets {

class RawLoggerNodelet : public RecorderNodelet<offline::RawLogger> {};

}  // namespace nodelets
}  // namespace surgsync

PLUGINLIB_EXPORT_CLASS(surgsync::nodelets::RawLoggerNodelet, nodelet::Nodelet)
