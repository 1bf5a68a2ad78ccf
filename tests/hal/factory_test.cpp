#include "hal/rig_devices.h"

#include <gtest/gtest.h>

#include "hal/drivers/pixel_convert.h"
#include "hal/sim/sim_world.h"

namespace er::hal {
namespace {

RigConfig SimConfig() {
  RigConfig c;
  Status s = LoadRigConfig(ER_SOURCE_DIR "/rig-config/sim.json", c);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return c;
}

TEST(RigDevices, SimConfigOpensEveryDevice) {
  const RigConfig config = SimConfig();
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(config, clock, d);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_NE(d.turntable, nullptr);
  EXPECT_NE(d.camera, nullptr);
  EXPECT_NE(d.range_scanner, nullptr);
  EXPECT_EQ(d.lights.size(), 2u);
  EXPECT_TRUE(d.lights.count(0) && d.lights.count(1));
  EXPECT_NE(d.button, nullptr);
  EXPECT_NE(d.status_led, nullptr);
  EXPECT_EQ(d.backends.size(), 1u);  // one world for every sim device
  const std::vector<Device*> sources = d.AttachmentSources();
  ASSERT_EQ(sources.size(), 3u);
  EXPECT_EQ(sources[0], d.camera.get());
  EXPECT_EQ(sources[2], d.turntable.get());
}

TEST(RigDevices, DevicesShareTheCallersWorld) {
  const RigConfig config = SimConfig();
  VirtualClock clock;
  std::shared_ptr<sim::SimWorld> world;
  ASSERT_TRUE(sim::SimWorld::Create(config, clock, world).ok());
  RigDevices d;
  Status s = OpenRigDevices(world, d);
  ASSERT_TRUE(s.ok()) << s.ToString();

  ASSERT_TRUE(d.turntable->Enable(true).ok());
  ASSERT_TRUE(d.turntable->MoveTo(3.0).ok());
  EXPECT_NEAR(world->table.RestAngle(), 3.0, 0.03);

  Nanos switched = 0;
  EXPECT_FALSE(world->LightOn(1));
  ASSERT_TRUE(d.lights.at(1)->Set(true, switched).ok());
  EXPECT_TRUE(world->LightOn(1));
  EXPECT_FALSE(world->LightOn(0));
  EXPECT_EQ(switched, clock.Now());

  // The button is active low on the chip; DriveLine takes the logical value.
  const Nanos t = clock.Now();
  ASSERT_TRUE(world->DriveLine("button", true, t + Ms(100)).ok());
  ASSERT_TRUE(world->DriveLine("button", false, t + Ms(300)).ok());
  Press p = Press::kLong;
  ASSERT_TRUE(d.button->WaitPress(Ms(2000), p).ok());
  EXPECT_EQ(p, Press::kShort);

  ASSERT_TRUE(d.status_led->Set(true).ok());
  EXPECT_TRUE(world->LineAsserted("led"));
}

TEST(RigDevices, MissingGpioChipIsNamedAndNothingStaysOpen) {
  RigConfig config = SimConfig();
  config.lines["step"].backend = "gpiod";  // sim0 is no GPIO chip on this machine
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(config, clock, d);
  EXPECT_EQ(s.code(), Code::kNotFound) << s.ToString();
  EXPECT_NE(s.message().find("$.lines.step: sim0 line 0"), std::string::npos) << s.message();
  EXPECT_EQ(d.turntable, nullptr);  // nothing half-open
  EXPECT_TRUE(d.backends.empty());
}

TEST(RigDevices, UnavailableDevicesAreNamed) {
  VirtualClock clock;
  {
    RigConfig config = SimConfig();
    config.turntable.backend = "grbl";
    config.turntable.port = "/dev/eigenrig-no-such-tty";
    RigDevices d;
    Status s = OpenRigDevices(config, clock, d);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("$.turntable"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("/dev/eigenrig-no-such-tty"), std::string::npos) << s.message();
  }
  {
    RigConfig config = SimConfig();
    config.camera.backend = "v4l2";
    config.camera.device = "/dev/eigenrig-no-such-video";
    RigDevices d;
    Status s = OpenRigDevices(config, clock, d);
    EXPECT_EQ(s.code(), Code::kNotFound);
    EXPECT_NE(s.message().find("/dev/eigenrig-no-such-video"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("$.camera"), std::string::npos) << s.message();
  }
}

TEST(RigDevices, SimLinesMustNotShareAnOffset) {
  RigConfig config = SimConfig();
  config.lines["led"].offset = config.lines["laser_left"].offset;
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(config, clock, d);
  EXPECT_EQ(s.code(), Code::kInvalidArgument);
  EXPECT_NE(s.message().find("$.lines.led"), std::string::npos) << s.message();
}

RigConfig Load(const std::string& name) {
  RigConfig c;
  Status s = LoadRigConfig(std::string(ER_SOURCE_DIR "/rig-config/") + name, c);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return c;
}

TEST(RigDevices, RealDevicesListsWhatIsNotSimulated) {
  EXPECT_TRUE(RealDevices(SimConfig()).empty());
  const std::vector<std::string> pi = RealDevices(Load("pi-stepper.json"));
  auto has = [](const std::vector<std::string>& v, const std::string& part) {
    for (const std::string& d : v)
      if (d.find(part) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has(pi, "$.lines.step (gpiod)"));
  EXPECT_TRUE(has(pi, "$.camera (v4l2)"));
  RigConfig grbl = Load("grbl.json");
  EXPECT_TRUE(has(RealDevices(grbl), "$.turntable (grbl on /dev/ttyUSB0)"));
  // The GRBL simulator behind a pseudo-terminal, on simulated lines and camera: all simulated.
  grbl.turntable.port = "sim:grbl";
  for (auto& [key, line] : grbl.lines) line.backend = "sim";
  grbl.camera.backend = "sim";
  EXPECT_TRUE(RealDevices(grbl).empty());
}

TEST(RigDevices, ABackendTheBuildLacksIsABadConfig) {
  RigConfig c = Load("pi-stepper.json");
  BuiltBackends none;
  EXPECT_TRUE(CheckBackendsBuilt(c, none).ok()) << "v4l2 RGB24 needs no optional library";
  c.camera.backend = "libcamera";
  Status s = CheckBackendsBuilt(c, none);
  EXPECT_EQ(s.code(), Code::kUnsupported);
  EXPECT_NE(s.message().find("$.camera.backend"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("libcamera-dev"), std::string::npos) << s.message();
  BuiltBackends libcamera_only;
  libcamera_only.libcamera = true;
  EXPECT_TRUE(CheckBackendsBuilt(c, libcamera_only).ok());
  c.camera.backend = "v4l2";
  c.camera.pixel_format = "MJPG";
  s = CheckBackendsBuilt(c, libcamera_only);
  EXPECT_EQ(s.code(), Code::kUnsupported);
  EXPECT_NE(s.message().find("libjpeg-dev"), std::string::npos) << s.message();
  // This build: what CMake found.
  EXPECT_EQ(ThisBuild().mjpg_decoding, CanConvert("MJPG"));
}

}  // namespace
}  // namespace er::hal
