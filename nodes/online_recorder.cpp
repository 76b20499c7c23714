// online_recorder: records synchronized packets into an online raw clip (see
// docs/online_recording.md). All the work is in surgsync::online::OnlineRecorder; the lifecycle (shared with the
// nodelet form) in surgsync::recorder::runRecordingNode.
#include <ros/ros.h>

#include "surgsync/online/online_recorder.h"
#include "surgsync/recorder/recording.h"

int main(int argc, char** argv) {
  // Ctrl-C must reach the recorder's StopControl, which finalizes the clip before exiting.
  ros::init(argc, argv, "online_recorder", ros::init_options::NoSigintHandler);
  ros::NodeHandle private_nh("~");
  surgsync::online::OnlineRecorder recorder(ros::NodeHandle(), private_nh);
  if (!recorder.configure()) return 1;
  return surgsync::recorder::runRecordingNode(recorder, private_nh);
}
