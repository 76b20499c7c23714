// Offline raw logger: every frame and every sample, matched afterwards by detached_match.py.
// All logic is in surgsync::offline::RawLogger (src/offline/raw_logger.cpp).
#include <ros/ros.h>

#include "surgsync/offline/raw_logger.h"
#include "surgsync/recorder/stop_control.h"

int main(int argc, char** argv) {
  // Ctrl-C must reach StopControl, so that the files are closed before roscpp shuts down.
  ros::init(argc, argv, "raw_logger", ros::init_options::NoSigintHandler);
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  surgsync::offline::RawLogger logger(nh, private_nh);
  if (!logger.configure()) return 1;
  surgsync::recorder::StopControl stop(private_nh);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  if (!logger.start()) return 1;
  stop.start(logger.config().duration_s);
  while (!stop.waitFor(0.5)) logger.logStatus();
  logger.stop(stop.reason());
  spinner.stop();
  return 0;
}
