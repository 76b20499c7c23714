// surgsync/OnlineRecorderNodelet: nodes/online_recorder.cpp in a nodelet manager (zero-copy
// images from a camera nodelet in the same manager). Parameters as the node's.
#include <pluginlib/class_list_macros.hpp>

#include "surgsync/nodelets/recorder_nodelet.h"
#include "surgsync/online/online_recorder.h"

namespace surgsync {
namespace nodelets {

class OnlineRecorderNodelet : public RecorderNodelet<online::OnlineRecorder> {};

}  // namespace nodelets
}  // namespace surgsync

PLUGINLIB_EXPORT_CLASS(surgsync::nodelets::OnlineRecorderNodelet, nodelet::Nodelet)
