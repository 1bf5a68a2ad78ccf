// The GRBL link timing keys of rig-config (turntable.grbl): parsed, range-checked with their
// JSON path, and defaulting to the driver's own defaults.
#include <fstream>

#include <gtest/gtest.h>

#include "common/rig_config.h"
#include "hal/grbl/grbl_turntable.h"

namespace er {
namespace {

nlohmann::json GrblJson() {
  nlohmann::json j;
  std::ifstream in(std::string(ER_SOURCE_DIR) + "/rig-config/grbl.json");
  in >> j;
  return j;
}

TEST(GrblConfig, TimingKeysParseAndDefaultToTheDriversDefaults) {
  nlohmann::json j = GrblJson();
  j["turntable"].erase("grbl");
  RigConfig c;
  Status s = ParseRigConfig(j, c, ER_SOURCE_DIR "/rig-config/grbl.json");
  ASSERT_TRUE(s.ok()) << s.ToString();
  const hal::GrblOptions driver;
  EXPECT_EQ(c.turntable.grbl.reply_timeout_ms, driver.reply_timeout_ms);
  EXPECT_EQ(c.turntable.grbl.retries, driver.retries);
  EXPECT_EQ(c.turntable.grbl.poll_ms, driver.poll_ms);

  j["turntable"]["grbl"] = {{"reply_timeout_ms", 250.0}, {"retries", 7}, {"poll_ms", 20.0}};
  s = ParseRigConfig(j, c, ER_SOURCE_DIR "/rig-config/grbl.json");
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(c.turntable.grbl.reply_timeout_ms, 250.0);
  EXPECT_EQ(c.turntable.grbl.retries, 7);
  EXPECT_EQ(c.turntable.grbl.poll_ms, 20.0);
}

TEST(GrblConfig, BadTimingKeysNameTheirPath) {
  nlohmann::json j = GrblJson();
  j["turntable"]["grbl"] = {{"retries", -1}, {"poll_ms", 0.0}, {"reply_ms", 5}};
  RigConfig c;
  const Status s = ParseRigConfig(j, c, ER_SOURCE_DIR "/rig-config/grbl.json");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("$.turntable.grbl.retries"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("$.turntable.grbl.poll_ms"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("$.turntable.grbl.reply_ms: unknown key"), std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace er
