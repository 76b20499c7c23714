#include "surgsync/recorder/param_reader.h"

#include <ros/console.h>

namespace surgsync {
namespace recorder {

namespace {

bool convert(const XmlRpc::XmlRpcValue& in, double* out) {
  if (in.getType() == XmlRpc::XmlRpcValue::TypeDouble) {
    *out = static_cast<double>(const_cast<XmlRpc::XmlRpcValue&>(in));
    return true;
  }
  if (in.getType() == XmlRpc::XmlRpcValue::TypeInt) {
    *out = static_cast<int>(const_cast<XmlRpc::XmlRpcValue&>(in));
    return true;
  }
  return false;
}

bool convert(const XmlRpc::XmlRpcValue& in, int* out) {
  if (in.getType() != XmlRpc::XmlRpcValue::TypeInt) return false;
  *out = static_cast<int>(const_cast<XmlRpc::XmlRpcValue&>(in));
  return true;
}

bool convert(const XmlRpc::XmlRpcValue& in, bool* out) {
  if (in.getType() != XmlRpc::XmlRpcValue::TypeBoolean) return false;
  *out = static_cast<bool>(const_cast<XmlRpc::XmlRpcValue&>(in));
  return true;
}

bool convert(const XmlRpc::XmlRpcValue& in, std::string* out) {
  if (in.getType() != XmlRpc::XmlRpcValue::TypeString) return false;
  *out = static_cast<std::string>(const_cast<XmlRpc::XmlRpcValue&>(in));
  return true;
}

}  // namespace

ParamReader::ParamReader(const ros::NodeHandle& private_nh)
    : lookup_([private_nh](const std::string& name, XmlRpc::XmlRpcValue* value) {
        return private_nh.getParam(name, *value);
      }) {}

ParamReader::ParamReader(Lookup lookup) : lookup_(std::move(lookup)) {}

bool ParamReader::get(const std::string& name, XmlRpc::XmlRpcValue* value, const char* old_name) {
  // The old name, when set, wins: launch files load config/*.yaml, which sets every new name, so
  // an old name the user still sets would otherwise be silently overridden by the file's default.
  if (old_name && lookup_(old_name, value)) {
    ROS_WARN("~%s is deprecated: rename it ~%s (the old name is still read, and wins, in this release)",
             old_name, name.c_str());
    deprecated_used_.push_back(old_name);
    return true;
  }
  return lookup_(name, value);
}

template <typename T>
void ParamReader::typedParam(const std::string& name, T* value, const char* old_name) {
  noteDefault(name, XmlRpc::XmlRpcValue(*value));
  XmlRpc::XmlRpcValue raw;
  T converted;
  if (get(name, &raw, old_name) && convert(raw, &converted)) *value = converted;
}

void ParamReader::param(const std::string& name, double* value, const char* old_name) {
  typedParam(name, value, old_name);
}
void ParamReader::param(const std::string& name, int* value, const char* old_name) {
  typedParam(name, value, old_name);
}
void ParamReader::param(const std::string& name, bool* value, const char* old_name) {
  typedParam(name, value, old_name);
}
void ParamReader::param(const std::string& name, std::string* value, const char* old_name) {
  typedParam(name, value, old_name);
}

void ParamReader::noteDefault(const std::string& name, XmlRpc::XmlRpcValue value) {
  defaults_.emplace_back(name, std::move(value));
}

}  // namespace recorder
}  // namespace surgsync
