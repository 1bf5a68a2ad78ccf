#include "hal/grbl/grbl_protocol.h"

#include <gtest/gtest.h>

namespace er::hal::grbl {
namespace {

TEST(GrblProtocol, ClassifiesEveryKindOfLine) {
  EXPECT_EQ(ParseLine("ok").kind, LineKind::kOk);
  Line e = ParseLine("error:9");
  EXPECT_EQ(e.kind, LineKind::kError);
  EXPECT_EQ(e.code, 9);
  Line a = ParseLine("ALARM:1");
  EXPECT_EQ(a.kind, LineKind::kAlarm);
  EXPECT_EQ(a.code, 1);
  Line b = ParseLine("Grbl 1.1h ['$' for help]");
  EXPECT_EQ(b.kind, LineKind::kBanner);
  EXPECT_EQ(b.text, "1.1h");
  Line st = ParseLine("$100=8.889");
  EXPECT_EQ(st.kind, LineKind::kSetting);
  EXPECT_EQ(st.code, 100);
  EXPECT_DOUBLE_EQ(st.value, 8.889);
  EXPECT_EQ(ParseLine("[MSG:'$H'|'$X' to unlock]").kind, LineKind::kMessage);
  EXPECT_EQ(ParseLine("").kind, LineKind::kEmpty);
  // Damaged versions of the above are unknown, never mistaken for something else.
  for (const char* bad : {"ok!", "o", "error:", "error:x9", "ALARM:", "Grbl", "$100=8.8.9",
                          "$1a0=3", "<Idle|MPos:1.0,2.0>", "okok"})
    EXPECT_EQ(ParseLine(bad).kind, LineKind::kUnknown) << bad;
}

TEST(GrblProtocol, StatusReportsParseStrictly) {
  auto r = ParseStatus("<Run|MPos:12.500,0.000,-1.250|FS:3600,0|WCO:5.000,0.000,0.000>");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->state, "Run");
  ASSERT_EQ(r->mpos.size(), 3u);
  EXPECT_DOUBLE_EQ(r->mpos[0], 12.5);
  EXPECT_DOUBLE_EQ(r->mpos[2], -1.25);
  ASSERT_EQ(r->wco.size(), 3u);
  EXPECT_DOUBLE_EQ(r->wco[0], 5.0);
  auto h = ParseStatus("<Hold:1|WPos:1.000,2.000,3.000,4.000|Bf:15,128|FS:0,0>");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->state, "Hold");
  EXPECT_EQ(h->substate, 1);
  EXPECT_EQ(h->wpos.size(), 4u);
  EXPECT_TRUE(h->mpos.empty());
  for (const char* bad : {"<Idle|MPos:1.000,2.000,3.000", "Idle|MPos:1,2,3>", "<Idel|MPos:1,2,3>",
                          "<Idle|MPos:1.0x0,2.000,3.000>", "<Idle|MPos:1.000,2.000>",
                          "<Idle|MPos:1.000;2.000,3.000>", "<Idle|FS:0,0>",
                          "<Idle|MPos:1,2,3|WPos:1,2,3>", "<Idle|MP#s:1,2,3>", "<Idle|MPos1,2,3>",
                          "<Idle|MPos:1.000,2.000,3.000|FS:0,$>", "<Idle:x|MPos:1,2,3>"})
    EXPECT_FALSE(ParseStatus(bad)) << bad;
  // A coordinate lost its point or a decimal on the wire: GRBL always prints 3 (mm) or 4 (inch)
  // decimals, so these are damage, not a table at 120000 (seen with the sim's byte loss).
  for (const char* bad : {"<Idle|MPos:120000,0.000,0.000|FS:0,0>", "<Idle|MPos:120.00,0.000,0.000|FS:0,0>",
                          "<Idle|MPos:120.000,0.000,0000|FS:0,0>", "<Idle|MPos:1.000,2.000,3.000|WCO:0.000,0000,0.000>",
                          "<Idle|WPos:12.34567,0.000,0.000>"})
    EXPECT_FALSE(ParseStatus(bad)) << bad;
  auto inch = ParseStatus("<Idle|MPos:4.7244,0.0000,-0.5000|FS:0,0>");
  ASSERT_TRUE(inch);
  EXPECT_DOUBLE_EQ(inch->mpos[0], 4.7244);
}

TEST(GrblProtocol, OffsetsAndMeanings) {
  auto o = ParseOffset("[G54:5.000,0.000,-2.000]");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->first, "G54");
  EXPECT_DOUBLE_EQ(o->second[2], -2.0);
  EXPECT_FALSE(ParseOffset("[G54:5.0q0,0.000]"));
  EXPECT_FALSE(ParseOffset("[G54:5000,0.000,-2.000]"));  // a dropped point
  EXPECT_NE(AlarmMeaning(1).find("hard limit"), std::string::npos);
  EXPECT_NE(AlarmMeaning(9).find("homing"), std::string::npos);
  EXPECT_NE(ErrorMeaning(9).find("alarm"), std::string::npos);
  EXPECT_TRUE(IsTransmissionError(2));    // bad number: a damaged line
  EXPECT_FALSE(IsTransmissionError(9));   // locked by an alarm: a real refusal
  EXPECT_EQ(AxisIndex("X"), 0);
  EXPECT_EQ(AxisIndex("A"), 3);
  EXPECT_EQ(AxisIndex("Q"), -1);
}

}  // namespace
}  // namespace er::hal::grbl
