// Simulated dVRK console: see include/surgsync/sim/dvrk_sim_node.h and config/sim.yaml.
#include <ros/ros.h>

#include "surgsync/sim/dvrk_sim_node.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "dvrk_sim");
  surgsync::sim::DvrkSimNode node{ros::NodeHandle(), ros::NodeHandle("~")};
  if (!node.configure()) return 1;
  node.run();
  return 0;
}
