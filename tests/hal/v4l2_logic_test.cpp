// The V4L2 backend's decisions without a device: format choice, control mapping, timestamps.
#include <linux/videodev2.h>

#include <gtest/gtest.h>

#include "hal/drivers/frame_sequence.h"
#include "hal/drivers/pixel_convert.h"
#include "hal/v4l2/v4l2_controls.h"
#include "hal/v4l2/v4l2_format.h"
#include "hal/v4l2/v4l2_timing.h"

namespace er::hal::v4l2 {
namespace {

TEST(V4l2Format, NamesAndFourccsRoundTrip) {
  for (const char* n : {"RGB24", "BGR24", "YUYV", "MJPG"}) EXPECT_EQ(FormatName(FourccOf(n)), n);
  EXPECT_EQ(FourccOf("NV12"), 0u);
  EXPECT_EQ(FormatName(V4L2_PIX_FMT_NV12), "NV12");
}

TEST(V4l2Format, TakesTheConfiguredFormatWhenOffered) {
  std::uint32_t f = 0;
  ASSERT_TRUE(ChooseFormat("YUYV", {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_RGB24}, f).ok());
  EXPECT_EQ(f, V4L2_PIX_FMT_YUYV);
}

TEST(V4l2Format, FallsBackToTheCheapestConvertibleFormat) {
  std::uint32_t f = 0;
  // A typical UVC webcam: MJPG and YUYV, no RGB24. YUYV needs no decoding, so it wins.
  ASSERT_TRUE(ChooseFormat("RGB24", {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV}, f).ok());
  EXPECT_EQ(f, V4L2_PIX_FMT_YUYV);
  ASSERT_TRUE(ChooseFormat("RGB24", {V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_BGR24}, f).ok());
  EXPECT_EQ(f, V4L2_PIX_FMT_BGR24);
  if (CanConvert("MJPG")) {
    ASSERT_TRUE(ChooseFormat("YUYV", {V4L2_PIX_FMT_MJPEG}, f).ok());
    EXPECT_EQ(f, V4L2_PIX_FMT_MJPEG);
  }
}

TEST(V4l2Format, NothingConvertibleNamesTheFieldAndWhatIsOffered) {
  std::uint32_t f = 0;
  Status s = ChooseFormat("RGB24", {V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_GREY}, f);
  ASSERT_EQ(s.code(), Code::kUnsupported);
  EXPECT_EQ(s.message().rfind("pixel_format:", 0), 0u) << s.message();
  EXPECT_NE(s.message().find("NV12"), std::string::npos);
  EXPECT_NE(s.message().find("GREY"), std::string::npos);
  EXPECT_EQ(ChooseFormat("RGB24", {}, f).code(), Code::kUnsupported);
}

TEST(V4l2Format, YuvEncodingComesFromTheFormatAndItsDefaults) {
  // A UVC webcam: sRGB colorspace, DEFAULT encoding and quantization -> BT.601 limited.
  YuvEncoding e = YuvEncodingOf(V4L2_COLORSPACE_SRGB, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT);
  EXPECT_EQ(e.matrix, YuvMatrix::kBt601);
  EXPECT_EQ(e.range, YuvRange::kLimited);
  // JPEG colorspace (full-range 601), as MJPG-derived YUYV is tagged.
  e = YuvEncodingOf(V4L2_COLORSPACE_JPEG, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT);
  EXPECT_EQ(e.matrix, YuvMatrix::kBt601);
  EXPECT_EQ(e.range, YuvRange::kFull);
  // REC709 by default, and explicit fields win over the colorspace's defaults.
  e = YuvEncodingOf(V4L2_COLORSPACE_REC709, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT);
  EXPECT_EQ(e.matrix, YuvMatrix::kBt709);
  EXPECT_EQ(e.range, YuvRange::kLimited);
  e = YuvEncodingOf(V4L2_COLORSPACE_SRGB, V4L2_YCBCR_ENC_709, V4L2_QUANTIZATION_FULL_RANGE);
  EXPECT_EQ(e.matrix, YuvMatrix::kBt709);
  EXPECT_EQ(e.range, YuvRange::kFull);
  e = YuvEncodingOf(V4L2_COLORSPACE_BT2020, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT);
  EXPECT_EQ(e.matrix, YuvMatrix::kBt2020);
}

TEST(V4l2Timing, TheFrameIntervalIsTheShortestThatHoldsTheExposure) {
  const std::vector<Fraction> uvc = {{1, 30}, {1, 15}, {1, 5}};
  auto pick = [&](double exposure_us) {
    const std::optional<Fraction> f = ChooseFrameInterval(exposure_us, uvc);
    return f ? f->Seconds() : -1.0;
  };
  EXPECT_DOUBLE_EQ(pick(8000), 1.0 / 30);
  EXPECT_DOUBLE_EQ(pick(1e6 / 30), 1.0 / 30);
  EXPECT_DOUBLE_EQ(pick(50000), 1.0 / 15);
  EXPECT_DOUBLE_EQ(pick(300000), 1.0 / 5);  // none holds it: the longest
  EXPECT_FALSE(ChooseFrameInterval(8000, {}).has_value());
  EXPECT_FALSE(ChooseFrameInterval(8000, {{0, 1}}).has_value());
}

TEST(V4l2Format, AnAdjustedSizeIsAnErrorNamingWidthAndHeight) {
  EXPECT_TRUE(CheckNegotiatedSize(640, 480, 640, 480, "").ok());
  Status s = CheckNegotiatedSize(1000, 700, 960, 720, "640x480, 960x720");
  ASSERT_EQ(s.code(), Code::kUnsupported);
  EXPECT_EQ(s.message().rfind("width, height:", 0), 0u);
  EXPECT_NE(s.message().find("960x720"), std::string::npos);
}

// A UVC webcam's controls, as uvcvideo reports them.
ControlSet Webcam() {
  ControlSet c;
  c[V4L2_CID_EXPOSURE_AUTO] = {V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", 0, 3, 1, 3, {1, 3}};
  c[V4L2_CID_EXPOSURE_AUTO_PRIORITY] = {V4L2_CID_EXPOSURE_AUTO_PRIORITY, "Priority", 0, 1, 1, 0, {}};
  c[V4L2_CID_EXPOSURE_ABSOLUTE] = {V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure", 3, 2047, 1, 250, {}};
  c[V4L2_CID_GAIN] = {V4L2_CID_GAIN, "Gain", 0, 255, 1, 64, {}};
  c[V4L2_CID_AUTO_WHITE_BALANCE] = {V4L2_CID_AUTO_WHITE_BALANCE, "AWB", 0, 1, 1, 1, {}};
  c[V4L2_CID_RED_BALANCE] = {V4L2_CID_RED_BALANCE, "Red", 0, 4095, 1, 1000, {}};
  c[V4L2_CID_BLUE_BALANCE] = {V4L2_CID_BLUE_BALANCE, "Blue", 0, 4095, 1, 1000, {}};
  return c;
}

std::int64_t ValueOf(const ControlPlan& p, std::uint32_t id, int* index = nullptr) {
  for (std::size_t i = 0; i < p.writes.size(); ++i)
    if (p.writes[i].id == id) {
      if (index) *index = static_cast<int>(i);
      return p.writes[i].value;
    }
  ADD_FAILURE() << "no write of control " << id;
  return -1;
}

TEST(V4l2Controls, ManualExposureGainAndWhiteBalanceOnAWebcam) {
  CameraSettings s;
  s.exposure_us = 8000;
  s.gain = 2.0;
  s.white_balance = {1.2, 1.0, 0.8};
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, Webcam(), true, p).ok());
  int auto_at = -1, value_at = -1;
  EXPECT_EQ(ValueOf(p, V4L2_CID_EXPOSURE_AUTO, &auto_at), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(ValueOf(p, V4L2_CID_EXPOSURE_ABSOLUTE, &value_at), 80);  // 100 us units
  EXPECT_LT(auto_at, value_at) << "auto exposure must be off before the value is written";
  EXPECT_EQ(ValueOf(p, V4L2_CID_EXPOSURE_AUTO_PRIORITY), 0);
  EXPECT_EQ(ValueOf(p, V4L2_CID_GAIN), 128);  // the default (64) is unity
  EXPECT_EQ(ValueOf(p, V4L2_CID_AUTO_WHITE_BALANCE), 0);
  EXPECT_EQ(ValueOf(p, V4L2_CID_RED_BALANCE), 1200);
  EXPECT_EQ(ValueOf(p, V4L2_CID_BLUE_BALANCE), 800);
  EXPECT_DOUBLE_EQ(p.exposure_us, 8000);
  EXPECT_DOUBLE_EQ(p.gain, 2.0);
  EXPECT_NEAR(p.white_balance[0], 1.2, 1e-9);
  EXPECT_NEAR(p.white_balance[2], 0.8, 1e-9);
  EXPECT_EQ(p.software_gains, (std::array<double, 3>{1, 1, 1}));
  EXPECT_TRUE(p.notes.empty());
}

TEST(V4l2Controls, OutOfRangeValuesAreClampedAndNotedOrRefusedWhenStrict) {
  CameraSettings s;
  s.exposure_us = 1e6;  // 10000 units, above the webcam's 2047
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, Webcam(), false, p).ok());
  EXPECT_EQ(ValueOf(p, V4L2_CID_EXPOSURE_ABSOLUTE), 2047);
  EXPECT_DOUBLE_EQ(p.exposure_us, 204700);
  ASSERT_EQ(p.notes.size(), 1u);
  EXPECT_EQ(p.notes[0].rfind("exposure_us:", 0), 0u);
  Status strict = PlanControls(s, Webcam(), true, p);
  EXPECT_EQ(strict.code(), Code::kUnsupported);
  EXPECT_NE(strict.message().find("exposure_us"), std::string::npos);
}

TEST(V4l2Controls, ValuesSnapToTheControlsStep) {
  ControlSet c;
  c[V4L2_CID_EXPOSURE_ABSOLUTE] = {V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure", 5, 1005, 10, 100, {}};
  CameraSettings s;
  s.exposure_us = 8340;  // 83.4 units -> the grid 5, 15, ..., 85
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, c, false, p).ok());
  EXPECT_EQ(ValueOf(p, V4L2_CID_EXPOSURE_ABSOLUTE), 85);
}

TEST(V4l2Controls, MissingControlsAreNotesAndWhiteBalanceGoesToSoftware) {
  // vivid: gain and autogain, no exposure or white-balance controls.
  ControlSet c;
  c[V4L2_CID_AUTOGAIN] = {V4L2_CID_AUTOGAIN, "Gain, Automatic", 0, 1, 1, 1, {}};
  c[V4L2_CID_GAIN] = {V4L2_CID_GAIN, "Gain", 0, 255, 1, 100, {}};
  CameraSettings s;
  s.white_balance = {1.1, 1.0, 0.9};
  ControlPlan p;
  ASSERT_TRUE(PlanControls(s, c, false, p).ok());
  EXPECT_EQ(ValueOf(p, V4L2_CID_AUTOGAIN), 0);
  EXPECT_EQ(ValueOf(p, V4L2_CID_GAIN), 100);
  EXPECT_EQ(p.software_gains, s.white_balance);
  EXPECT_DOUBLE_EQ(p.exposure_us, 0);  // left to the device
  ASSERT_GE(p.notes.size(), 2u);
  Status strict = PlanControls(s, c, true, p);
  EXPECT_EQ(strict.code(), Code::kUnsupported);
  EXPECT_NE(strict.message().find("exposure_us"), std::string::npos);
  EXPECT_EQ(strict.message().find("white_balance"), std::string::npos)
      << "software white balance honours the config";
}

TEST(V4l2Controls, AnAutoExposureMenuWithoutManualIsNoted) {
  ControlSet c = Webcam();
  c[V4L2_CID_EXPOSURE_AUTO].menu = {3};  // aperture priority only
  ControlPlan p;
  ASSERT_TRUE(PlanControls(CameraSettings{}, c, false, p).ok());
  for (const ControlWrite& w : p.writes) EXPECT_NE(w.id, static_cast<std::uint32_t>(V4L2_CID_EXPOSURE_AUTO));
  ASSERT_FALSE(p.notes.empty());
  EXPECT_NE(p.notes[0].find("manual"), std::string::npos);
}

TEST(V4l2Timing, StartOfExposureStampsAreTakenAsTheyAre) {
  BufferTime t{5'000'000'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE,
               5'100'000'000};
  bool exact = false;
  EXPECT_EQ(ExposureStartNs(t, 8000, 33'333'333, &exact), 5'000'000'000);
  EXPECT_TRUE(exact);
}

TEST(V4l2Timing, EndOfFrameStampsErrEarlyByExposureAndOneFrame) {
  BufferTime t{5'000'000'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF,
               5'100'000'000};
  bool exact = true;
  EXPECT_EQ(ExposureStartNs(t, 8000, 33'333'333, &exact), 5'000'000'000 - 8'000'000 - 33'333'333);
  EXPECT_FALSE(exact);
  // Never later than a true start: exposure + readout <= exposure + frame interval.
  const Nanos true_start = t.timestamp_ns - 8'000'000 - 20'000'000;  // a 20 ms readout
  EXPECT_LE(ExposureStartNs(t, 8000, 33'333'333), true_start);
}

TEST(V4l2Timing, OtherClocksFallBackToTheDequeueTime) {
  BufferTime t{123, V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN | V4L2_BUF_FLAG_TSTAMP_SRC_SOE, 9'000'000'000};
  EXPECT_EQ(ExposureStartNs(t, 1000, 50'000'000), 9'000'000'000 - 1'000'000 - 50'000'000);
}

TEST(FrameSequence, CountsGapsAcrossWrapsAndRestarts) {
  SequenceTracker s;
  std::int64_t dropped = -1;
  EXPECT_EQ(s.Next(0, dropped), 0);
  EXPECT_EQ(dropped, 0);
  EXPECT_EQ(s.Next(1, dropped), 1);
  EXPECT_EQ(dropped, 0);
  EXPECT_EQ(s.Next(4, dropped), 4);
  EXPECT_EQ(dropped, 2);
  EXPECT_EQ(s.Next(4, dropped), 4);  // a repeated number drops nothing
  EXPECT_EQ(dropped, 0);
  EXPECT_EQ(s.total_dropped(), 2);
  // A restart: the driver counts from 0 again; ours keeps increasing.
  s.Restart();
  EXPECT_EQ(s.Next(0, dropped), 5);
  EXPECT_EQ(dropped, 0);
  s.Restart();
  EXPECT_EQ(s.Next(3, dropped), 9);  // the first three of the new stream were dropped
  EXPECT_EQ(dropped, 3);
  // A 32-bit wrap counts forward.
  SequenceTracker w;
  w.Next(0xFFFFFFFEu, dropped);
  const std::int64_t before = w.Next(0xFFFFFFFFu, dropped);
  EXPECT_EQ(w.Next(2u, dropped), before + 3);
  EXPECT_EQ(dropped, 2);
}

}  // namespace
}  // namespace er::hal::v4l2
