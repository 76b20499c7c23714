// Configuration validation: each bad value gives one reason naming the parameter.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "surgsync/recorder/meta_data.h"
#include "surgsync/recorder/recorder_config.h"

using namespace surgsync::recorder;
namespace fs = std::filesystem;

namespace {

RecorderConfig validConfig() {
  RecorderConfig config;
  config.data_root = (fs::temp_directory_path() / "surgsync_test_config_root").string();
  return config;
}

}  // namespace

TEST(RecorderConfig, DefaultsAreValid) { EXPECT_EQ(validateRecorderConfig(validConfig()), ""); }

TEST(RecorderConfig, UnknownArmIsRejected) {
  RecorderConfig config = validConfig();
  config.streams.arms = {"PSM1", "PSM4"};
  const std::string reason = validateRecorderConfig(config);
  EXPECT_NE(reason.find("unknown arm 'PSM4'"), std::string::npos) << reason;
}

TEST(RecorderConfig, ContactArmMustBeARecordedPsm) {
  RecorderConfig config = validConfig();
  config.streams.contact_arms = {"PSM3"};
  EXPECT_NE(validateRecorderConfig(config).find("contact_arms"), std::string::npos);
}

TEST(RecorderConfig, UnwritableDataRootIsRejectedAndNotCreated) {
  if (geteuid() == 0) {
    // root may write anywhere: use a path below a regular file instead.
    RecorderConfig config = validConfig();
    config.data_root = "/etc/hostname/clips";
    EXPECT_NE(validateRecorderConfig(config).find("data_root"), std::string::npos);
    return;
  }
  RecorderConfig config = validConfig();
  config.data_root = "/proc/surgsync_clips";
  EXPECT_NE(validateRecorderConfig(config).find("data_root"), std::string::npos);
  EXPECT_FALSE(fs::exists(config.data_root));
}

TEST(RecorderConfig, MetaDataVocabularyIsChecked) {
  RecorderConfig config = validConfig();
  config.meta.skill_level = "novice";
  EXPECT_NE(validateRecorderConfig(config).find("skill_level"), std::string::npos);
  config = validConfig();
  config.meta.tools = {{"PSM1", "Hammer"}};
  EXPECT_NE(validateRecorderConfig(config).find("Hammer"), std::string::npos);
  config = validConfig();
  config.meta.case_type = "Ex-vivo";
  config.meta.tools = {{"PSM1", "Large_Needle_Driver"}};
  EXPECT_EQ(validateRecorderConfig(config), "");
}

TEST(RecorderConfig, ToolTypesGoIntoMetaDataJson) {
  RecorderConfig config = validConfig();
  config.meta.tool_types = {{"ECM", "SURGSYNC_SIM"}};
  EXPECT_NE(validateRecorderConfig(config).find("~tool_types names 'ECM'"), std::string::npos);
  // free text (the toolbox checks the names): a dVRK tool definition name or the simulator's
  config.meta.tool_types = {{"PSM1", "SURGSYNC_SIM"}, {"PSM3", "LARGE_NEEDLE_DRIVER_400006"}};
  EXPECT_EQ(validateRecorderConfig(config), "");
  const nlohmann::json meta = metaDataJson(config.meta, "test");
  EXPECT_EQ(meta["tool_types"]["PSM1"], "SURGSYNC_SIM");
  EXPECT_TRUE(meta["tool_types"]["PSM2"].is_null());  // not set: the toolbox falls back to its config
  EXPECT_EQ(meta["tool_types"]["PSM3"], "LARGE_NEEDLE_DRIVER_400006");
  EXPECT_TRUE(metaDataJson(MetaData{}, "test")["tool_types"]["PSM1"].is_null());
}

TEST(RecorderConfig, NegativeDurationIsRejected) {
  RecorderConfig config = validConfig();
  config.duration_s = -1.0;
  EXPECT_NE(validateRecorderConfig(config).find("duration"), std::string::npos);
}

TEST(RecorderConfig, SplitListAcceptsSpacesAndCommas) {
  EXPECT_EQ(splitList("PSM1, PSM2 ECM"), (std::vector<std::string>{"PSM1", "PSM2", "ECM"}));
  EXPECT_TRUE(splitList("  ").empty());
}

TEST(RecorderConfig, CalibrationDirFilesMustParse) {
  const fs::path dir = fs::temp_directory_path() / ("surgsync_test_calibration_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
  };
  const std::string valid =
      "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1, 0, 2, 0, 1, 3, 0, 0, 1]}\n";
  write("left.yaml", valid);
  write("right.yaml", valid);
  RecorderConfig config = validConfig();
  config.calibration_dir = dir.string();
  EXPECT_EQ(validateRecorderConfig(config), "");

  write("right.yaml", "image_width: [640\nimage_height: 480\n");
  std::string reason = validateRecorderConfig(config);
  EXPECT_NE(reason.find("right.yaml is not valid YAML"), std::string::npos) << reason;

  write("right.yaml", "image_width: 640\ncamera_matrix: {data: [1, 2]}\n");
  reason = validateRecorderConfig(config);
  EXPECT_NE(reason.find("image_width and image_height must be"), std::string::npos) << reason;

  write("right.yaml", "image_width: 640\nimage_height: 480\ncamera_matrix: {data: [1, 2]}\n");
  reason = validateRecorderConfig(config);
  EXPECT_NE(reason.find("camera_matrix.data must hold 9 numbers"), std::string::npos) << reason;
  fs::remove_all(dir);
}
