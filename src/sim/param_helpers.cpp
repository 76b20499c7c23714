#include "surgsync/sim/param_helpers.h"

#include <algorithm>
#include <sstream>

#include <ros/package.h>

#include "surgsync/dvrk/interface.h"
#include "surgsync/sim/camera_model.h"

namespace surgsync {
namespace sim {

std::optional<std::vector<Arm>> parseArmList(const std::string& text, const std::string& param) {
  std::vector<Arm> arms;
  for (const std::string& word : dvrk::splitList(text)) {
    const std::optional<Arm> arm = armFromName(word);
    if (!arm) {
      ROS_FATAL("~%s: unknown arm '%s' (use PSM1, PSM2, PSM3, ECM)", param.c_str(), word.c_str());
      return std::nullopt;
    }
    if (std::find(arms.begin(), arms.end(), *arm) != arms.end()) {
      ROS_FATAL("~%s: arm '%s' listed twice", param.c_str(), word.c_str());
      return std::nullopt;
    }
    arms.push_back(*arm);
  }
  return arms;
}

bool parseOptionalArm(const std::string& text, const std::string& param, std::optional<Arm>* arm) {
  if (text.empty()) {
    arm->reset();
    return true;
  }
  *arm = armFromName(text);
  if (!*arm) {
    ROS_FATAL("~%s: unknown arm '%s' (use PSM1, PSM2, PSM3, ECM or empty)", param.c_str(),
              text.c_str());
    return false;
  }
  return true;
}

bool readOperatorProfile(ros::NodeHandle& private_nh, const char* node, OperatorProfile* profile) {
  const std::string name = readParam<std::string>(private_nh, "operator_profile", "none");
  const int seed = readParam<int>(private_nh, "operator_seed", 0);
  const std::optional<OperatorProfile> found = operatorProfile(name, static_cast<uint64_t>(seed));
  if (!found) {
    ROS_FATAL("%s: ~operator_profile must be one of %s, got '%s'", node, operatorProfileNames(),
              name.c_str());
    return false;
  }
  *profile = *found;
  return true;
}

std::string resolveUrl(const std::string& url) {
  const std::string prefix = "package://";
  if (url.compare(0, prefix.size(), prefix) != 0) return pathFromUrl(url);
  const std::string rest = url.substr(prefix.size());
  const size_t slash = rest.find('/');
  const std::string package_path = ros::package::getPath(rest.substr(0, slash));
  if (package_path.empty()) return "";
  return slash == std::string::npos ? package_path : package_path + rest.substr(slash);
}

}  // namespace sim
}  // namespace surgsync
