// The libcamera backend's decisions without a camera (or libcamera itself).
#include "hal/libcamera/libcamera_logic.h"

#include <gtest/gtest.h>

namespace er::hal::libcam {
namespace {

TEST(LibcameraLogic, FormatsMapToLibcamerasByteOrder) {
  FormatChoice f;
  ASSERT_TRUE(ChooseFormat("RGB24", f).ok());
  EXPECT_EQ(f.libcamera_name, "BGR888");  // DRM fourcc, little-endian: R, G, B in memory
  EXPECT_EQ(f.native, "RGB24");
  ASSERT_TRUE(ChooseFormat("BGR24", f).ok());
  EXPECT_EQ(f.libcamera_name, "RGB888");
  EXPECT_EQ(f.native, "BGR24");
  ASSERT_TRUE(ChooseFormat("YUYV", f).ok());
  EXPECT_EQ(f.libcamera_name, "YUYV");
  Status s = ChooseFormat("NV12", f);
  EXPECT_EQ(s.code(), Code::kUnsupported);
  EXPECT_EQ(s.message().rfind("pixel_format:", 0), 0u);
}

ControlsOffered PiCamera() {
  ControlsOffered o;
  o.ae_enable = {true, 0, 1};
  o.exposure_time_us = {true, 14, 66666};
  o.analogue_gain = {true, 1.0, 16.0};
  o.awb_enable = {true, 0, 1};
  o.colour_gains = {true, 0.0, 32.0};
  return o;
}

TEST(LibcameraLogic, ManualControlsWithAeAndAwbOff) {
  CameraSettings s;
  s.exposure_us = 8000;
  s.gain = 2.5;
  s.white_balance = {1.8, 1.2, 1.5};
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, PiCamera(), true, p).ok());
  EXPECT_TRUE(p.ae_off);
  EXPECT_TRUE(p.awb_off);
  ASSERT_TRUE(p.exposure_time_us && p.analogue_gain && p.colour_gains);
  EXPECT_EQ(*p.exposure_time_us, 8000);
  EXPECT_FLOAT_EQ(*p.analogue_gain, 2.5f);
  EXPECT_FLOAT_EQ((*p.colour_gains)[0], 1.5f);   // R / G
  EXPECT_FLOAT_EQ((*p.colour_gains)[1], 1.25f);  // B / G
  EXPECT_EQ(p.software_gains, (std::array<double, 3>{1.2, 1.2, 1.2}));
  EXPECT_NEAR(p.white_balance[0], 1.8, 1e-6);
  EXPECT_NEAR(p.white_balance[2], 1.5, 1e-6);
  EXPECT_TRUE(p.notes.empty());
}

TEST(LibcameraLogic, ClampedOrMissingControlsAreNotesOrStrictErrors) {
  CameraSettings s;
  s.exposure_us = 200000;  // beyond the sensor's 66666 us frame
  s.gain = 40;
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, PiCamera(), false, p).ok());
  EXPECT_EQ(*p.exposure_time_us, 66666);
  EXPECT_FLOAT_EQ(*p.analogue_gain, 16.0f);
  EXPECT_EQ(p.notes.size(), 2u);
  Status strict = PlanControls(s, PiCamera(), true, p);
  EXPECT_EQ(strict.code(), Code::kUnsupported);
  EXPECT_NE(strict.message().find("exposure_us"), std::string::npos);
  EXPECT_NE(strict.message().find("gain"), std::string::npos);

  ControlsOffered uvc;  // a UVC camera through libcamera: AE only
  uvc.ae_enable = {true, 0, 1};
  s = CameraSettings{};
  s.white_balance = {1.1, 1.0, 0.9};
  ASSERT_TRUE(PlanControls(s, uvc, false, p).ok());
  EXPECT_FALSE(p.exposure_time_us.has_value());
  EXPECT_EQ(p.software_gains, s.white_balance);
  EXPECT_FALSE(PlanControls(s, uvc, true, p).ok());
}

TEST(LibcameraLogic, ExposureStartIsOneExposureBeforeTheSensorTimestamp) {
  // A Raspberry Pi stamps the first row's readout: the row began exposing 8 ms before.
  EXPECT_EQ(ExposureStartNs(std::optional<std::int64_t>(7'000'000'000), 7'050'000'000, 8000,
                            33'000'000),
            7'000'000'000 - 8'000'000);
  EXPECT_EQ(ExposureStartNs(std::nullopt, 7'050'000'000, 8000, 33'000'000),
            7'050'000'000 - 8'000'000 - 33'000'000);
}

TEST(LibcameraLogic, AFrameExposedWhileTheTableMovedFailsTheSettleCheck) {
  // The table settles at t = 10 s; a 20 ms exposure read out 5 ms after it began 15 ms before.
  const Nanos settled = 10'000'000'000;
  const Nanos readout = settled + 5'000'000;
  EXPECT_LT(ExposureStartNs(std::optional<std::int64_t>(readout), 0, 20000, 33'000'000), settled);
  // Read out 25 ms after the settle: exposed wholly after it.
  EXPECT_GE(ExposureStartNs(std::optional<std::int64_t>(settled + 25'000'000), 0, 20000, 33'000'000),
            settled);
}

TEST(LibcameraLogic, TheStampClockIsFoundFromTheFirstFrame) {
  const Nanos mono = 500'000'000'000;            // 500 s since boot, awake
  const Nanos boot = mono + 3'600'000'000'000;   // and an hour suspended
  StampClockChoice c;
  ASSERT_TRUE(ChooseStampClock(mono - 20'000'000, mono, boot, kNsPerSec, c).ok());
  EXPECT_EQ(c.clock, StampClock::kMonotonic);
  EXPECT_EQ(c.to_monotonic_ns, 0);
  ASSERT_TRUE(ChooseStampClock(boot - 20'000'000, mono, boot, kNsPerSec, c).ok());
  EXPECT_EQ(c.clock, StampClock::kBoottime);
  EXPECT_EQ(boot - 20'000'000 + c.to_monotonic_ns, mono - 20'000'000);
  // A realtime (epoch) stamp, or one from the future, is on neither.
  EXPECT_EQ(ChooseStampClock(1'766'000'000'000'000'000, mono, boot, kNsPerSec, c).code(), Code::kIo);
  EXPECT_EQ(ChooseStampClock(mono + 50'000'000, mono, mono, kNsPerSec, c).code(), Code::kIo);
}

TEST(LibcameraLogic, ModeControlsSetExposureAndGainManual) {
  // libcamera 0.4+ on a Pi: ExposureTimeMode and AnalogueGainMode, no AeEnable.
  ControlsOffered o = PiCamera();
  o.ae_enable = {};
  o.exposure_time_mode = {true, 0, 1};
  o.analogue_gain_mode = {true, 0, 1};
  CameraSettings s;
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, o, true, p).ok());
  EXPECT_FALSE(p.ae_off);
  EXPECT_TRUE(p.exposure_manual);
  EXPECT_TRUE(p.gain_manual);
  // Both offered (the Pi's libcamera 0.4): both set.
  o.ae_enable = {true, 0, 1};
  ASSERT_TRUE(PlanControls(s, o, true, p).ok());
  EXPECT_TRUE(p.ae_off && p.exposure_manual && p.gain_manual);
  // Neither: exposure cannot be fixed.
  o.ae_enable = {};
  o.exposure_time_mode = {};
  EXPECT_EQ(PlanControls(s, o, true, p).code(), Code::kUnsupported);
}

TEST(LibcameraLogic, AFrameCountsOnlyOnceItsMetadataShowsThePlannedControls) {
  CameraSettings s;
  s.exposure_us = 8000;
  s.gain = 2.0;
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, PiCamera(), true, p).ok());
  EXPECT_FALSE(ControlsApplied(p, 33000.0, 1.0));    // still the automatic values
  EXPECT_FALSE(ControlsApplied(p, 8000.0, 1.0));     // exposure there, gain not yet
  EXPECT_FALSE(ControlsApplied(p, 7500.0, 2.0));     // 6% short
  EXPECT_TRUE(ControlsApplied(p, 7968.0, 2.0));      // quantised to whole lines
  EXPECT_TRUE(ControlsApplied(p, 8000.0, 1.985f));   // a gain register step
  EXPECT_TRUE(ControlsApplied(p, std::nullopt, std::nullopt));
}

TEST(LibcameraLogic, EmptyOrFirstPicksTheFirstCamera) {
  EXPECT_TRUE(WantsFirstCamera(""));
  EXPECT_TRUE(WantsFirstCamera("first"));
  EXPECT_FALSE(WantsFirstCamera("/base/soc/i2c0mux/i2c@1/imx219@10"));
}

}  // namespace
}  // namespace er::hal::libcam
