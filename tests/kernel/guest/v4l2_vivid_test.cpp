// Runs inside the kernel-driver test guest: the V4L2 backend against the real vivid driver
// (/dev/video0, "vivid-000-vid-cap"): format negotiation, mmap streaming, buffer timestamps,
// controls, a stream restart, and a capture of N frames with monotonic timestamps and no gap in
// the sequence numbers. Skips outside such a guest.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/v4l2/v4l2_camera.h"

namespace er::hal {
namespace {

// The first video node whose driver is vivid, or "".
std::string VividNode() {
  for (int i = 0; i < 8; ++i) {
    const std::string path = "/dev/video" + std::to_string(i);
    const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) continue;
    v4l2_capability cap{};
    const bool ok = ::ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0 &&
                    std::strcmp(reinterpret_cast<const char*>(cap.driver), "vivid") == 0 &&
                    (cap.device_caps & V4L2_CAP_VIDEO_CAPTURE) && (cap.device_caps & V4L2_CAP_STREAMING);
    ::close(fd);
    if (ok) return path;
  }
  return "";
}

#define REQUIRE_VIVID()                                                   \
  const std::string node = VividNode();                                   \
  if (node.empty()) GTEST_SKIP() << "no vivid capture node (runs in the kernel-test guest)"

CameraConfig Config(const std::string& node) {
  CameraConfig c;
  c.backend = "v4l2";
  c.device = node;
  c.width = 640;
  c.height = 480;
  c.pixel_format = "RGB24";
  c.exposure_us = 8000;
  c.timeout_ms = 5000;
  return c;
}

CameraSettings Settings(const CameraConfig& c) {
  CameraSettings s;
  s.width = c.width;
  s.height = c.height;
  s.pixel_format = c.pixel_format;
  s.exposure_us = c.exposure_us;
  s.gain = c.gain;
  return s;
}

// Captures n frames: every one RGB24 of the asked size, timestamps strictly increasing and not in
// the future, sequence numbers without a gap. Returns the last sequence number.
std::int64_t CaptureRun(Camera& cam, int n, std::int64_t after_seq = -1) {
  RealClock clock;
  CameraFrame f;
  Nanos last_ts = 0;
  std::int64_t last_seq = after_seq;
  for (int i = 0; i < n; ++i) {
    const Status s = cam.Capture(f, Ms(5000));
    EXPECT_TRUE(s.ok()) << "frame " << i << ": " << s.ToString();
    if (!s.ok()) return last_seq;
    EXPECT_EQ(f.width, 640);
    EXPECT_EQ(f.height, 480);
    EXPECT_EQ(f.pixel_format, "RGB24");
    EXPECT_EQ(f.data.size(), 640u * 480u * 3u);
    EXPECT_GT(f.exposure_start_ns, last_ts) << "frame " << i << ": timestamps increase";
    EXPECT_LE(f.exposure_start_ns, clock.Now()) << "CLOCK_MONOTONIC, not in the future";
    if (last_seq >= 0 && i > 0) {
      EXPECT_EQ(f.sequence, last_seq + 1) << "frame " << i << ": no gap";
    }
    last_ts = f.exposure_start_ns;
    last_seq = f.sequence;
  }
  return last_seq;
}

TEST(GuestV4l2, NegotiatesStreamsAndTimestampsOnVivid) {
  REQUIRE_VIVID();
  const CameraConfig c = Config(node);
  std::unique_ptr<Camera> cam;
  Status s = v4l2::V4l2Camera::Open(c, cam);
  ASSERT_TRUE(s.ok()) << s.ToString();
  s = cam->Configure(Settings(c));
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_TRUE(cam->Start().ok());
  CaptureRun(*cam, 30);
  // vivid's test pattern is not flat: the frame carries real pixels, not zeros.
  CameraFrame f;
  ASSERT_TRUE(cam->Capture(f, Ms(5000)).ok());
  int distinct = 0;
  for (std::size_t i = 3; i < f.data.size(); i += 997) distinct += f.data[i] != f.data[i - 3];
  EXPECT_GT(distinct, 10);
  ASSERT_TRUE(cam->Stop().ok());
}

TEST(GuestV4l2, SurvivesAStreamRestart) {
  REQUIRE_VIVID();
  const CameraConfig c = Config(node);
  std::unique_ptr<Camera> cam;
  ASSERT_TRUE(v4l2::V4l2Camera::Open(c, cam).ok());
  ASSERT_TRUE(cam->Configure(Settings(c)).ok());
  ASSERT_TRUE(cam->Start().ok());
  CaptureRun(*cam, 5);
  ASSERT_TRUE(cam->Stop().ok());
  // The sequencer restarts a camera that timed out this way; the stream must come back.
  ASSERT_TRUE(cam->Start().ok());
  CaptureRun(*cam, 10);
  ASSERT_TRUE(cam->Stop().ok());
}

// Every control the node offers (VIDIOC_QUERYCTRL with V4L2_CTRL_FLAG_NEXT_CTRL), by id; the
// list goes to the console so the closing note can name what vivid offers.
std::map<std::uint32_t, v4l2_queryctrl> EnumerateControls(const std::string& node) {
  std::map<std::uint32_t, v4l2_queryctrl> out;
  const int fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return out;
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (::ioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if (q.type != V4L2_CTRL_TYPE_CTRL_CLASS && !(q.flags & V4L2_CTRL_FLAG_DISABLED)) {
      out[q.id] = q;
      std::printf("[vivid-ctrl] 0x%08x %-28s type %u  %d..%d step %d default %d\n", q.id,
                  reinterpret_cast<const char*>(q.name), q.type, q.minimum, q.maximum, q.step,
                  q.default_value);
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  ::close(fd);
  return out;
}

// The value the driver holds, read on a second file handle both ways (G_CTRL and G_EXT_CTRLS).
bool ReadControl(const std::string& node, std::uint32_t id, std::int32_t& value) {
  const int fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return false;
  v4l2_control c{};
  c.id = id;
  v4l2_ext_control e{};
  e.id = id;
  v4l2_ext_controls ec{};
  ec.which = V4L2_CTRL_WHICH_CUR_VAL;
  ec.count = 1;
  ec.controls = &e;
  const bool ok = ::ioctl(fd, VIDIOC_G_CTRL, &c) == 0 && ::ioctl(fd, VIDIOC_G_EXT_CTRLS, &ec) == 0;
  ::close(fd);
  EXPECT_EQ(c.value, e.value) << "G_CTRL and G_EXT_CTRLS agree on control 0x" << std::hex << id;
  value = c.value;
  return ok;
}

// vivid offers GAIN (with AUTOGAIN in an auto cluster; while AUTOGAIN is on, reading GAIN gives
// a volatile, clock-derived value). The backend maps camera.gain onto GAIN with the control's
// default as unity; the driver must hold exactly that value, with AUTOGAIN off, before and while
// streaming. A gain past the control's range is clamped to its maximum.
TEST(GuestV4l2, GainControlIsSetAndReadBack) {
  REQUIRE_VIVID();
  const auto ctrls = EnumerateControls(node);
  ASSERT_TRUE(ctrls.count(V4L2_CID_GAIN)) << "vivid offers GAIN";
  ASSERT_TRUE(ctrls.count(V4L2_CID_AUTOGAIN)) << "vivid offers AUTOGAIN";
  const v4l2_queryctrl& g = ctrls.at(V4L2_CID_GAIN);
  ASSERT_GT(g.default_value, 0);
  for (double gain : {1.5, 0.37, 1.0, 3.0}) {
    SCOPED_TRACE("camera.gain " + std::to_string(gain));
    CameraConfig c = Config(node);
    c.gain = gain;
    const std::int32_t want = std::clamp<std::int32_t>(
        static_cast<std::int32_t>(std::lround(gain * g.default_value)), g.minimum, g.maximum);
    std::unique_ptr<Camera> cam;
    ASSERT_TRUE(v4l2::V4l2Camera::Open(c, cam).ok());
    const Status s = cam->Configure(Settings(c));
    ASSERT_TRUE(s.ok()) << s.ToString();
    std::int32_t v = -1, autogain = -1;
    ASSERT_TRUE(ReadControl(node, V4L2_CID_AUTOGAIN, autogain));
    ASSERT_TRUE(ReadControl(node, V4L2_CID_GAIN, v));
    EXPECT_EQ(autogain, 0) << "auto gain off";
    EXPECT_EQ(v, want) << "GAIN read back";
    ASSERT_TRUE(cam->Start().ok());
    CaptureRun(*cam, 3);
    ASSERT_TRUE(ReadControl(node, V4L2_CID_GAIN, v));
    EXPECT_EQ(v, want) << "GAIN holds while streaming";
    ASSERT_TRUE(cam->Stop().ok());
  }
}

TEST(GuestV4l2, RefusesASizeTheDeviceCannotGive) {
  REQUIRE_VIVID();
  CameraConfig c = Config(node);
  c.width = 17;
  c.height = 3;
  std::unique_ptr<Camera> cam;
  ASSERT_TRUE(v4l2::V4l2Camera::Open(c, cam).ok());
  const Status s = cam->Configure(Settings(c));
  EXPECT_FALSE(s.ok()) << "vivid cannot give 17x3; the backend must not silently take another size";
}

}  // namespace
}  // namespace er::hal
