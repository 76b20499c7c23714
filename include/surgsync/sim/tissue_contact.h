// Simulated contact digital input: raised while the tool tip is deeper (along the left endoscope
// camera's optical axis) than the tissue plane z = tissue_depth_m.
#pragma once
#include <optional>

#include <opencv2/core.hpp>

#include "surgsync/sim/trajectory.h"

namespace surgsync {
namespace sim {

class TissueContact {
 public:
  TissueContact(const cv::Matx44d& camera_from_base, double tissue_depth_m);
  // The new state when it changed with this sample (the first call always reports).
  std::optional<bool> update(const Vec3& tip_base_m);
  bool touching(const Vec3& tip_base_m) const;

 private:
  cv::Matx44d camera_from_base_;
  double tissue_depth_m_;
  std::optional<bool> state_;
};

}  // namespace sim
}  // namespace surgsync
