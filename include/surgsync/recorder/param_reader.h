// Reads a recorder node's ~parameters. One reader for every parameter so that a renamed parameter's
// old name keeps working for a release (with a warning), and so that test_config_defaults can list
// every parameter a node reads with its C++ default and compare them with config/*.yaml.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>

namespace surgsync {
namespace recorder {

class ParamReader {
 public:
  // The value of ~name, false when it is not set.
  using Lookup = std::function<bool(const std::string& name, XmlRpc::XmlRpcValue* value)>;

  // From the parameter server (the node's private namespace).
  explicit ParamReader(const ros::NodeHandle& private_nh);
  // From any source (tests: a YAML file, or nothing at all for the defaults).
  explicit ParamReader(Lookup lookup);

  // The raw value of ~name. With `old_name` (the name before a rename): when ~old_name is set its
  // value is used, with a ROS_WARN that it is deprecated (launch files set every new name from
  // config/*.yaml, so the old name must win to keep working). False when neither is set.
  bool get(const std::string& name, XmlRpc::XmlRpcValue* value, const char* old_name = nullptr);

  // *value holds the default on entry and the parameter's value on return; a value of the wrong
  // type leaves the default (as ros::NodeHandle::param does; an int is accepted for a double).
  void param(const std::string& name, double* value, const char* old_name = nullptr);
  void param(const std::string& name, int* value, const char* old_name = nullptr);
  void param(const std::string& name, bool* value, const char* old_name = nullptr);
  void param(const std::string& name, std::string* value, const char* old_name = nullptr);

  // For a parameter read through get(): records its default for defaults().
  void noteDefault(const std::string& name, XmlRpc::XmlRpcValue value);
  // Every parameter read, with its C++ default, in reading order.
  const std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>>& defaults() const { return defaults_; }
  // The deprecated names that were used (each also warned about once).
  const std::vector<std::string>& deprecatedNamesUsed() const { return deprecated_used_; }

 private:
  template <typename T>
  void typedParam(const std::string& name, T* value, const char* old_name);

  Lookup lookup_;
  std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>> defaults_;
  std::vector<std::string> deprecated_used_;
};

}  // namespace recorder
}  // namespace surgsync
