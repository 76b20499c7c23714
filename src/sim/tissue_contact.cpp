#include "surgsync/sim/tissue_contact.h"

#include "surgsync/sim/camera_model.h"

namespace surgsync {
namespace sim {

TissueContact::TissueContact(const cv::Matx44d& camera_from_base, double tissue_depth_m)
    : camera_from_base_(camera_from_base), tissue_depth_m_(tissue_depth_m) {}

bool TissueContact::touching(const Vec3& tip_base_m) const {
  return transformPoint(camera_from_base_, tip_base_m)[2] > tissue_depth_m_;
}

std::optional<bool> TissueContact::update(const Vec3& tip_base_m) {
  const bool now = touching(tip_base_m);
  if (state_ && *state_ == now) return std::nullopt;
  state_ = now;
  return now;
}

}  // namespace sim
}  // namespace surgsync
