// The libgpiod adapter (1.6 or 2, whichever the build found). The mapping from rig-config to line requests is tested everywhere; the
// lines themselves need a GPIO chip, which this machine and CI lack, so those tests skip unless
// ER_GPIOD_TEST_CHIP (e.g. a gpio-sim or gpio-mockup chip) and ER_GPIOD_TEST_LINE are set.
#include "hal/gpiod/gpiod_line.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "hal/gpiod/gpiod_request.h"

namespace er::hal {
namespace {

using namespace gpiod_backend;

LineConfig Line(const std::string& direction) {
  LineConfig l;
  l.backend = "gpiod";
  l.chip = "gpiochip0";
  l.offset = 17;
  l.direction = direction;
  return l;
}

TEST(GpiodRequest, ChipNamesResolveToNodesOrLabels) {
  EXPECT_EQ(ResolveChip("gpiochip0"), (ChipLocation{"/dev/gpiochip0", ChipLookup::kPath}));
  EXPECT_EQ(ResolveChip("/dev/gpiochip4"), (ChipLocation{"/dev/gpiochip4", ChipLookup::kPath}));
  EXPECT_EQ(ResolveChip("2"), (ChipLocation{"/dev/gpiochip2", ChipLookup::kPath}));
  EXPECT_EQ(ResolveChip("pinctrl-bcm2711"),
            (ChipLocation{"pinctrl-bcm2711", ChipLookup::kLabel}));
  EXPECT_EQ(ResolveChip("gpiochipX"), (ChipLocation{"gpiochipX", ChipLookup::kLabel}));
}

TEST(GpiodRequest, OutputsMapDirectionAndActiveLow) {
  LineConfig l = Line("output");
  LineRequestSpec r = MakeLineRequest(l, "eigenrig");
  EXPECT_EQ(r.consumer, "eigenrig");
  EXPECT_TRUE(r.output);
  EXPECT_FALSE(r.active_low);
  EXPECT_EQ(r.bias, LineBias::kAsIs);
  l.active_low = true;
  l.bias = "pull-up";  // meaningless on a push-pull output: not requested (the kernel refuses it)
  r = MakeLineRequest(l, "eigenrig");
  EXPECT_TRUE(r.active_low);
  EXPECT_EQ(r.bias, LineBias::kAsIs);
}

TEST(GpiodRequest, InputsRequestBothEdgesAndBias) {
  LineConfig l = Line("input");
  LineRequestSpec r = MakeLineRequest(l, "eigenrig");
  EXPECT_FALSE(r.output);
  EXPECT_FALSE(r.active_low);
  const std::pair<const char*, LineBias> cases[] = {{"pull-up", LineBias::kPullUp},
                                                    {"pull-down", LineBias::kPullDown},
                                                    {"disable", LineBias::kDisabled},
                                                    {"as-is", LineBias::kAsIs}};
  for (const auto& [bias, want] : cases) {
    l.bias = bias;
    l.active_low = true;
    r = MakeLineRequest(l, "eigenrig");
    EXPECT_EQ(r.bias, want) << bias;
    EXPECT_TRUE(r.active_low) << bias;
  }
}

TEST(GpiodRequest, EventStampsEndUpOnTheMonotonicClock) {
  const Nanos mono = 5'000 * kNsPerSec;                 // 5000 s since boot
  const Nanos real = 1'700'000'000LL * kNsPerSec;       // 2023, wall clock
  // Linux >= 5.7: already monotonic.
  EXPECT_EQ(EventTimeToMonotonic(mono - Ms(3), mono, real), mono - Ms(3));
  // Older kernels: realtime, shifted onto the monotonic clock.
  EXPECT_EQ(EventTimeToMonotonic(real - Ms(3), mono, real), mono - Ms(3));
}

TEST(GpiodLine, MissingChipIsAStatusNamingChipLineAndErrno) {
  LineConfig l = Line("output");
  l.chip = "gpiochip97";
  if (std::filesystem::exists("/dev/gpiochip97")) GTEST_SKIP() << "a gpiochip97 exists here";
  std::unique_ptr<DigitalOutput> out;
  Status s = OpenGpiodOutput("step", l, out);
  EXPECT_EQ(s.code(), Code::kNotFound) << s.ToString();
  EXPECT_NE(s.message().find("gpiochip97 line 17"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("errno 2"), std::string::npos) << s.ToString();
  EXPECT_EQ(out, nullptr);
  l.direction = "input";
  l.line_name = "GPIO17";
  std::unique_ptr<DigitalInput> in;
  s = OpenGpiodInput("index", l, in);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("gpiochip97 line \"GPIO17\""), std::string::npos) << s.ToString();
}

TEST(GpiodLine, DirectionMismatchIsRefusedBeforeTouchingHardware) {
  std::unique_ptr<DigitalOutput> out;
  EXPECT_EQ(OpenGpiodOutput("index", Line("input"), out).code(), Code::kInvalidArgument);
  std::unique_ptr<DigitalInput> in;
  EXPECT_EQ(OpenGpiodInput("step", Line("output"), in).code(), Code::kInvalidArgument);
}

// Needs a chip whose line may be toggled freely: gpio-sim (`modprobe gpio-sim` + configfs) or
// gpio-mockup (`modprobe gpio-mockup gpio_mockup_ranges=-1,8`).
TEST(GpiodLine, RealChipOutputAndInput) {
  const char* chip = std::getenv("ER_GPIOD_TEST_CHIP");
  const char* line = std::getenv("ER_GPIOD_TEST_LINE");
  if (!chip || !line)
    GTEST_SKIP() << "no GPIO chip for tests: set ER_GPIOD_TEST_CHIP=gpiochipN and "
                    "ER_GPIOD_TEST_LINE=offset (a gpio-sim or gpio-mockup chip) to run";
  LineConfig l = Line("output");
  l.chip = chip;
  l.offset = std::atoi(line);
  {
    std::unique_ptr<DigitalOutput> out;
    Status s = OpenGpiodOutput("test-out", l, out);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_TRUE(out->Set(true).ok());
    EXPECT_TRUE(out->Set(false).ok());
  }
  l.direction = "input";
  std::unique_ptr<DigitalInput> in;
  Status s = OpenGpiodInput("test-in", l, in);
  ASSERT_TRUE(s.ok()) << s.ToString();
  bool v = true;
  EXPECT_TRUE(in->Read(v).ok());
  Edge e;
  EXPECT_EQ(in->WaitEdge(Ms(20), e).code(), Code::kTimeout);  // nobody drives it
}

TEST(GpiodLine, PiStepperExampleConfigLoads) {
  RigConfig c;
  Status s = LoadRigConfig(ER_SOURCE_DIR "/rig-config/pi-stepper.json", c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(c.turntable.backend, "stepper");
  ASSERT_TRUE(c.lines.count("step"));
  EXPECT_EQ(c.lines.at("step").backend, "gpiod");
  EXPECT_EQ(c.lines.at("step").line_name, "GPIO17");
  EXPECT_TRUE(c.lines.at("enable").active_low);
  EXPECT_EQ(c.lines.at("button").bias, "pull-up");
}

}  // namespace
}  // namespace er::hal
