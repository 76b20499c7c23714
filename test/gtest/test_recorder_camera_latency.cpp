// Camera latencies from parameters and latency_probe.py's file (no master).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "surgsync/recorder/camera_latency.h"

using namespace surgsync::recorder;

namespace {
std::string writeFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(CameraLatency, FileOverridesParametersAndZeroIsUncalibrated) {
  const std::string file = writeFile("latency.json",
      R"({"left": {"latency_ms": 35.5, "std_ms": 0.5, "p99_ms": 36.9, "n": 300}})");
  std::map<std::string, CameraLatency> out;
  std::string error;
  ASSERT_TRUE(resolveCameraLatencies({{"left", 10.0}, {"right", 12.0}, {"side", 0.0}}, file, &out,
                                     &error)) << error;
  EXPECT_DOUBLE_EQ(out["left"].latency_ms, 35.5);
  EXPECT_EQ(out["left"].source, "latency_file " + file);
  EXPECT_DOUBLE_EQ(out["right"].latency_ms, 12.0);
  EXPECT_EQ(out["right"].source, "parameter");
  EXPECT_EQ(out["side"].source, kLatencyUncalibrated);
  EXPECT_EQ(latencyNs(out["left"]), 35500000);
}

TEST(CameraLatency, BadFilesAndValuesAreOneLineErrors) {
  std::map<std::string, CameraLatency> out;
  std::string error;
  EXPECT_FALSE(resolveCameraLatencies({{"left", 0.0}}, "/nonexistent/latency.json", &out, &error));
  EXPECT_NE(error.find("cannot be read"), std::string::npos);
  EXPECT_FALSE(resolveCameraLatencies({{"left", 0.0}}, writeFile("bad.json", "{not json"), &out,
                                      &error));
  EXPECT_NE(error.find("not valid JSON"), std::string::npos);
  EXPECT_FALSE(resolveCameraLatencies(
      {{"left", 0.0}}, writeFile("nolat.json", R"({"left": {"std_ms": 1}})"), &out, &error));
  EXPECT_NE(error.find("no numeric latency_ms"), std::string::npos);
  EXPECT_FALSE(resolveCameraLatencies({{"left", 5000.0}}, "", &out, &error));
  EXPECT_NE(error.find("within"), std::string::npos);
  EXPECT_EQ(error.find('\n'), std::string::npos);
}
