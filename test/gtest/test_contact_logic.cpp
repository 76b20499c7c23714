// Host-side test of the firmware's contact rule (firmware/contact_sensor/contact_logic.h) on the
// case table shared with the Python mirror (test/data/contact_hysteresis_cases.json).
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "contact_logic.h"

namespace {

nlohmann::json load_cases() {
  std::ifstream in(std::string(SURGSYNC_TEST_DATA_DIR) + "/contact_hysteresis_cases.json");
  EXPECT_TRUE(in.good()) << "cannot open the case table in " << SURGSYNC_TEST_DATA_DIR;
  return nlohmann::json::parse(in)["cases"];
}

TEST(ContactLogic, CaseTable) {
  const nlohmann::json cases = load_cases();
  ASSERT_FALSE(cases.empty());
  for (const auto& c : cases) {
    contact_logic::Channel channel =
        contact_logic::make_channel(c["threshold"].get<long>(), c["hysteresis"].get<long>());
    const auto& readings = c["readings"];
    const auto& expected = c["contact"];
    ASSERT_EQ(readings.size(), expected.size()) << c["name"];
    for (size_t i = 0; i < readings.size(); ++i) {
      EXPECT_EQ(contact_logic::update(channel, readings[i].get<long>()), expected[i].get<int>() == 1)
          << c["name"] << " reading #" << i;
    }
  }
}

// Input:     300  -2  -2  300
// Decision:   1    0   0   1   (an error never sticks at contact, and recovery is immediate)
TEST(ContactLogic, ErrorCodeReleasesThenRecovers) {
  contact_logic::Channel channel = contact_logic::make_channel(205, 20);
  EXPECT_TRUE(contact_logic::update(channel, 300));
  EXPECT_FALSE(contact_logic::update(channel, -2));
  EXPECT_FALSE(contact_logic::update(channel, -2));
  EXPECT_TRUE(contact_logic::update(channel, 300));
}

}  // namespace
