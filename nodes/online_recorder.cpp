// online_recorder: records synchronized packets into an online raw clip (see README, "Online
// recording"). All the work is in surgsync::online::OnlineRecorder.
#include <ros/ros.h>

#include "surgsync/online/online_recorder.h"

int main(int argc, char** argv) {
  // Ctrl-C must reach the recorder's StopControl, which finalizes the clip before exiting.
  ros::init(argc, argv, "online_recorder", ros::init_options::NoSigintHandler);
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  surgsync::online::OnlineRecorder recorder(nh, private_nh);
  if (!recorder.configure()) return 1;
  ros::AsyncSpinner spinner(2);  // image conversion and 1 kHz kinematics side by side
  spinner.start();
  const int code = recorder.run();
  spinner.stop();
  return code;
}
