// Offline raw logger: every frame and every sample, matched afterwards by detached_match.py.
// All logic is in surgsync::offline::RawLogger (src/offline/raw_logger.cpp); the lifecycle (shared
// with the nodelet form) in surgsync::recorder::runRecordingNode.
#include <ros/ros.h>

#include "surgsync/offline/raw_logger.h"
#include "surgsync/recorder/recording.h"

int main(int argc, char** argv) {
  // Ctrl-C must reach StopControl, so that the files are closed before roscpp shuts down.
  ros::init(argc, argv, "raw_logger", ros::init_options::NoSigintHandler);
  ros::NodeHandle private_nh("~");
  surgsync::offline::RawLogger logger(ros::NodeHandle(), private_nh);
  if (!logger.configure()) return 1;
  return surgsync::recorder::runRecordingNode(logger, private_nh);
}
