// Simulated stereo endoscope + side camera: see include/surgsync/sim/camera_sim_node.h.
#include <ros/ros.h>

#include "surgsync/sim/camera_sim_node.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "camera_sim");
  surgsync::sim::CameraSimNode node{ros::NodeHandle(), ros::NodeHandle("~")};
  if (!node.configure()) return 1;
  node.run();
  return 0;
}
