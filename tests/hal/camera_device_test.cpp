// The real camera backends through the factory, against whatever the machine has: a V4L2 node
// (ER_V4L2_DEVICE, else the first /dev/video*), a libcamera camera. Without one they skip.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <time.h>

#include "hal/rig_devices.h"
#include "tests/support/small_sim_json.h"

namespace er::hal {
namespace {

RigConfig CameraRig(const std::string& backend, const std::string& device) {
  RigConfig c;
  c = test::SimRigConfig();
  c.camera.backend = backend;
  c.camera.device = device;
  return c;
}

std::string FirstVideoNode() {
  if (const char* env = std::getenv("ER_V4L2_DEVICE")) return env;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec))
    if (e.path().filename().string().rfind("video", 0) == 0) return e.path().string();
  return "";
}

Nanos MonotonicNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

// Streams a few frames and checks what every backend promises.
void StreamsFrames(Camera& cam, const RigConfig& rig) {
  CameraSettings s;
  s.width = rig.camera.width;
  s.height = rig.camera.height;
  s.pixel_format = rig.camera.pixel_format;
  Status st = cam.Configure(s);
  if (st.code() == Code::kUnsupported) GTEST_SKIP() << "the device cannot do 640x480: " << st.ToString();
  ASSERT_TRUE(st.ok()) << st.ToString();
  const Nanos before = MonotonicNow();
  ASSERT_TRUE(cam.Start().ok());
  std::int64_t last = -1;
  for (int i = 0; i < 3; ++i) {
    CameraFrame f;
    st = cam.Capture(f, Ms(3000));
    ASSERT_TRUE(st.ok()) << st.ToString();
    EXPECT_EQ(f.pixel_format, "RGB24");
    EXPECT_EQ(f.data.size(), static_cast<std::size_t>(s.width * s.height * 3));
    EXPECT_GT(f.sequence, last);
    last = f.sequence;
    // The exposure began after the stream started (less the conservative margin) and before now.
    EXPECT_LE(f.exposure_start_ns, MonotonicNow());
    EXPECT_GT(f.exposure_start_ns, before - Ms(1000));
  }
  EXPECT_TRUE(cam.Stop().ok());
  // A restart, as the sequencer does after a timeout.
  ASSERT_TRUE(cam.Start().ok());
  CameraFrame f;
  EXPECT_TRUE(cam.Capture(f, Ms(3000)).ok());
  EXPECT_GT(f.sequence, last);
  EXPECT_TRUE(cam.Stop().ok());
}

TEST(V4l2Camera, NonVideoPathsAreRefusedNamingTheDevice) {
  for (const char* path : {"/dev/null", "/nonexistent/video9"}) {
    const RigConfig rig = CameraRig("v4l2", path);
    VirtualClock clock;
    RigDevices d;
    Status s = OpenRigDevices(rig, clock, d);
    ASSERT_FALSE(s.ok()) << path;
    EXPECT_NE(s.message().find("$.camera"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  }
}

TEST(V4l2Camera, StreamsFromARealDevice) {
  const std::string node = FirstVideoNode();
  if (node.empty()) GTEST_SKIP() << "no /dev/video* (set ER_V4L2_DEVICE to choose one)";
  const RigConfig rig = CameraRig("v4l2", node);
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(rig, clock, d);
  ASSERT_TRUE(s.ok()) << s.ToString();
  StreamsFrames(*d.camera, rig);
}

TEST(LibcameraCamera, StreamsFromTheFirstCamera) {
  const RigConfig rig = CameraRig("libcamera", "first");
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(rig, clock, d);
  if (s.code() == Code::kUnsupported) GTEST_SKIP() << s.ToString();
  if (s.code() == Code::kNotFound) GTEST_SKIP() << "libcamera lists no camera: " << s.ToString();
  ASSERT_TRUE(s.ok()) << s.ToString();
  StreamsFrames(*d.camera, rig);
}

}  // namespace
}  // namespace er::hal
