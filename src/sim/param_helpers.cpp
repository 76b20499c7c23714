#include "surgsync/sim/param_helpers.h"

#include <algorithm>
#include <sstream>

#include <ros/package.h>

#include "surgsync/sim/camera_model.h"

namespace surgsync {
namespace sim {

std::optional<std::vector<Arm>> parseArmList(const std::string& text, const std::string& param) {
  std::string spaced = text;
  for (char& c : spaced) {
    if (c == ',') c = ' ';
  }
  std::istringstream words(spaced);
  std::vector<Arm> arms;
  std::string word;
  while (words >> word) {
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
