// surgsync/CameraSimNodelet: nodes/camera_sim.cpp in a nodelet manager. Each frame is a fresh
// sensor_msgs::ImagePtr (ImageMessages::kShared; with ~image_transport compressed a fresh
// CompressedImagePtr), so recorder nodelets in the same manager receive the buffer itself.
// Parameters as the node's (config/sim.yaml).
#include <memory>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include "surgsync/sim/camera_sim_node.h"

namespace surgsync {
namespace nodelets {

class CameraSimNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    camera_ = std::make_unique<sim::CameraSimNode>(getNodeHandle(), getPrivateNodeHandle(),
                                                   sim::ImageMessages::kShared);
    if (!camera_->configure()) {
      NODELET_FATAL("bad configuration (see above): shutting the nodelet manager down");
      ros::requestShutdown();
      return;
    }
    camera_->start();  // the camera threads; the destructor stops and joins them
  }

  std::unique_ptr<sim::CameraSimNode> camera_;
};

}  // namespace nodelets
}  // namespace surgsync

PLUGINLIB_EXPORT_CLASS(surgsync::nodelets::CameraSimNodelet, nodelet::Nodelet)
