// The C++ defaults of the recorders equal config/*.yaml: every parameter a node reads (as listed by
// recorder::ParamReader while reading with nothing set) is a key of its file with the same value,
// and every key of the file is a parameter the node reads. Also: renamed parameters' old names.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <string>

#include <yaml-cpp/yaml.h>

#include "surgsync/offline/raw_logger.h"
#include "surgsync/online/online_config.h"
#include "surgsync/recorder/param_reader.h"
#include "surgsync/recorder/recorder_config.h"
#include "surgsync/recorder/recording.h"

using surgsync::recorder::ParamReader;
using Defaults = std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>>;

namespace {

ParamReader nothingSet() {
  return ParamReader([](const std::string&, XmlRpc::XmlRpcValue*) { return false; });
}

ParamReader from(std::map<std::string, XmlRpc::XmlRpcValue> values) {
  return ParamReader([values](const std::string& name, XmlRpc::XmlRpcValue* value) {
    const auto found = values.find(name);
    if (found == values.end()) return false;
    *value = found->second;
    return true;
  });
}

// A YAML scalar with the type rosparam would give it.
XmlRpc::XmlRpcValue toXmlRpc(const YAML::Node& node) {
  if (node.IsSequence()) {
    XmlRpc::XmlRpcValue list;
    list.setSize(static_cast<int>(node.size()));
    for (size_t i = 0; i < node.size(); ++i) list[static_cast<int>(i)] = toXmlRpc(node[i]);
    return list;
  }
  const std::string text = node.Scalar();
  if (node.Tag() == "!") return XmlRpc::XmlRpcValue(text);  // quoted: a string
  if (std::regex_match(text, std::regex("[-+]?[0-9]+"))) return XmlRpc::XmlRpcValue(std::stoi(text));
  if (std::regex_match(text, std::regex("[-+]?[0-9]*\\.[0-9]+([eE][-+]?[0-9]+)?"))) {
    return XmlRpc::XmlRpcValue(std::stod(text));
  }
  if (text == "true" || text == "false") return XmlRpc::XmlRpcValue(text == "true");
  return XmlRpc::XmlRpcValue(text);
}

std::string show(XmlRpc::XmlRpcValue value) { return value.toXml(); }

bool sameValue(XmlRpc::XmlRpcValue cpp, XmlRpc::XmlRpcValue yaml) {
  using T = XmlRpc::XmlRpcValue;
  // A double parameter written as a whole number in YAML ("100") is read as that double.
  if (cpp.getType() == T::TypeDouble && yaml.getType() == T::TypeInt) {
    return static_cast<double>(cpp) == static_cast<int>(yaml);
  }
  if (cpp.getType() != yaml.getType()) return false;
  switch (cpp.getType()) {
    case T::TypeDouble: return std::fabs(static_cast<double>(cpp) - static_cast<double>(yaml)) < 1e-12;
    case T::TypeInt: return static_cast<int>(cpp) == static_cast<int>(yaml);
    case T::TypeBoolean: return static_cast<bool>(cpp) == static_cast<bool>(yaml);
    case T::TypeString: return static_cast<std::string>(cpp) == static_cast<std::string>(yaml);
    case T::TypeArray:
      if (cpp.size() != yaml.size()) return false;
      for (int i = 0; i < cpp.size(); ++i) {
        if (!sameValue(cpp[i], yaml[i])) return false;
      }
      return true;
    default: return false;
  }
}

void expectFileEqualsDefaults(const std::string& file, const Defaults& defaults) {
  const YAML::Node yaml = YAML::LoadFile(std::string(SURGSYNC_SOURCE_DIR) + "/config/" + file);
  std::set<std::string> read;
  for (const auto& [name, value] : defaults) {
    read.insert(name);
    const YAML::Node entry = yaml[name];
    if (!entry) {
      ADD_FAILURE() << name << " is read by the node (C++ default " << show(value) << ") but not in " << file;
      continue;
    }
    EXPECT_TRUE(sameValue(value, toXmlRpc(entry)))
        << file << ": " << name << " is " << entry << " but the C++ default is " << show(value);
  }
  for (const auto& entry : yaml) {
    const std::string key = entry.first.as<std::string>();
    EXPECT_TRUE(read.count(key)) << file << " has " << key << ", which the node does not read";
  }
}

Defaults recorderDefaults() {
  ParamReader params = nothingSet();
  surgsync::recorder::RecorderConfig config;
  std::string error;
  EXPECT_TRUE(surgsync::recorder::readRecorderConfig(params, &config, &error)) << error;
  surgsync::recorder::readNodeletExitWhenDone(params);
  return params.defaults();
}

Defaults without(const Defaults& all, const Defaults& shared) {
  std::set<std::string> names;
  for (const auto& entry : shared) names.insert(entry.first);
  Defaults own;
  for (const auto& entry : all) {
    if (!names.count(entry.first)) own.push_back(entry);
  }
  return own;
}

}  // namespace

TEST(ConfigDefaults, RecorderYamlEqualsTheSharedDefaults) {
  expectFileEqualsDefaults("recorder.yaml", recorderDefaults());
}

TEST(ConfigDefaults, OnlineRecorderYamlEqualsItsDefaults) {
  ParamReader params = nothingSet();
  surgsync::online::OnlineRecorderConfig config;
  std::string error;
  ASSERT_TRUE(surgsync::online::readOnlineConfig(params, &config, &error)) << error;
  expectFileEqualsDefaults("online_recorder.yaml", without(params.defaults(), recorderDefaults()));
}

TEST(ConfigDefaults, RawLoggerYamlEqualsItsDefaults) {
  ParamReader params = nothingSet();
  surgsync::offline::RawLoggerOptions options;
  std::string error;
  ASSERT_TRUE(surgsync::offline::readRawLoggerOptions(params, &options, &error)) << error;
  expectFileEqualsDefaults("raw_logger.yaml", params.defaults());
}

TEST(ConfigDefaults, OldNamesStillWorkAndWin) {
  ParamReader params = from({{"duration", XmlRpc::XmlRpcValue(4.0)},
                             {"no_data_warning", XmlRpc::XmlRpcValue(7)},
                             {"buffer_span", XmlRpc::XmlRpcValue(3.0)},
                             {"status_period", XmlRpc::XmlRpcValue(0.0)},
                             // launch files load the yaml, which sets the new name too
                             {"duration_s", XmlRpc::XmlRpcValue(0.0)}});
  surgsync::online::OnlineRecorderConfig config;
  std::string error;
  ASSERT_TRUE(surgsync::online::readOnlineConfig(params, &config, &error)) << error;
  EXPECT_EQ(config.common.duration_s, 4.0);
  EXPECT_EQ(config.common.no_data_warning_s, 7.0);
  EXPECT_EQ(config.buffer_span_s, 3.0);
  EXPECT_EQ(config.status_period_s, 0.0);
  EXPECT_EQ(params.deprecatedNamesUsed(),
            (std::vector<std::string>{"duration", "no_data_warning", "buffer_span", "status_period"}));

  ParamReader raw = from({{"status_period", XmlRpc::XmlRpcValue(2.5)}});
  surgsync::offline::RawLoggerOptions options;
  ASSERT_TRUE(surgsync::offline::readRawLoggerOptions(raw, &options, &error)) << error;
  EXPECT_EQ(options.status_period_s, 2.5);
}

TEST(ConfigDefaults, StatusPeriodZeroIsOffInBothAndNegativeIsInvalid) {
  surgsync::online::OnlineRecorderConfig online;
  online.status_period_s = 0.0;
  EXPECT_EQ(surgsync::online::validateOnlineConfig(online), "");
  online.status_period_s = -1.0;
  EXPECT_NE(surgsync::online::validateOnlineConfig(online).find("~status_period_s"), std::string::npos);

  ParamReader raw = from({{"status_period_s", XmlRpc::XmlRpcValue(-1.0)}});
  surgsync::offline::RawLoggerOptions options;
  std::string error;
  EXPECT_FALSE(surgsync::offline::readRawLoggerOptions(raw, &options, &error));
  EXPECT_NE(error.find("~status_period_s"), std::string::npos);
  ParamReader zero = from({{"status_period_s", XmlRpc::XmlRpcValue(0.0)}});
  EXPECT_TRUE(surgsync::offline::readRawLoggerOptions(zero, &options, &error)) << error;
}
