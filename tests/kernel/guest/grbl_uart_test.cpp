// Runs inside the kernel-driver test guest: the GRBL driver over the libserial backend on the
// guest's /dev/ttyS1, a real 8250 UART (QEMU's emulation) whose other end is the GRBL simulator
// on the host (tests/kernel/host/grbl_sim_host.cpp). ER_GUEST_GRBL_CASE says which faults the
// host injects this boot: clean | lossy | silent | alarm. Skips outside such a guest.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/grbl/grbl_turntable.h"
#include "hal/serial/libserial_port.h"

namespace er::hal {
namespace {

std::string Case() {
  const char* c = std::getenv("ER_GUEST_GRBL_CASE");
  return c ? c : "";
}

#define REQUIRE_GRBL_CASE(name)                                                      \
  if (Case() != name) GTEST_SKIP() << "this boot's GRBL case is '" << Case() << "'"

TurntableConfig TableConfig() {
  TurntableConfig t;
  t.backend = "grbl";
  t.port = "/dev/ttyS1";
  t.steps_per_rev = 200;
  t.microsteps = 16;
  t.gear_ratio = 1.0;
  t.units_per_degree = 1.0;
  t.max_speed_dps = 600.0;  // the host simulator's default $110 (36000 units/min)
  t.accel_dps2 = 1000.0;
  t.settle_ms = 5.0;
  t.timeout_ms = 8000.0;
  return t;
}

// An emulated CPU answers slower than a real one: timeouts are generous, retries as shipped.
GrblOptions GuestOptions() {
  GrblOptions o;
  o.reply_timeout_ms = 400.0;
  o.retries = 4;
  o.poll_ms = 20.0;
  o.reset_timeout_ms = 3000.0;
  return o;
}

Status OpenTable(std::unique_ptr<GrblTurntable>& table) {
  std::unique_ptr<LibSerialPort> port;
  ER_RETURN_IF_ERROR(LibSerialPort::Open("/dev/ttyS1", SerialPortOptions{}, port));
  table = std::make_unique<GrblTurntable>(TableConfig(), GuestOptions(), std::move(port), SystemClock());
  return table->Open();
}

// Six stops 30 degrees apart, each settled at its target as the board reports it.
void ScanSixStops(GrblTurntable& table) {
  Nanos last = 0;
  for (int i = 1; i <= 6; ++i) {
    const Status s = table.MoveTo(30.0 * i);
    ASSERT_TRUE(s.ok()) << "stop " << i << ": " << s.ToString();
    Nanos settled = 0;
    ASSERT_TRUE(table.WaitSettled(settled).ok());
    EXPECT_GT(settled, last);
    last = settled;
    EXPECT_NEAR(table.MeasuredAngle(), 30.0 * i, 0.01) << "stop " << i;
  }
}

TEST(GuestGrbl, CleanLinkHandshakeAndScan) {
  REQUIRE_GRBL_CASE("clean");
  std::unique_ptr<GrblTurntable> table;
  const Status s = OpenTable(table);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(table->Version(), "1.1h");
  EXPECT_NEAR(table->Settings().at(110), 600.0 * 60.0, 1e-6);
  ScanSixStops(*table);
  EXPECT_EQ(table->GetStats().garbled_lines, 0);
}

TEST(GuestGrbl, LossyLinkIsRiddenOut) {
  REQUIRE_GRBL_CASE("lossy");
  std::unique_ptr<GrblTurntable> table;
  Status s = OpenTable(table);
  for (int i = 0; i < 3 && !s.ok(); ++i) s = OpenTable(table);  // a lost banner byte: reset again
  ASSERT_TRUE(s.ok()) << s.ToString();
  ScanSixStops(*table);
  const auto st = table->GetStats();
  EXPECT_GT(st.lost_replies + st.garbled_lines + st.resends, 0) << "the faults reached the driver";
}

TEST(GuestGrbl, SilentBoardIsAFaultNotAHang) {
  REQUIRE_GRBL_CASE("silent");
  std::unique_ptr<GrblTurntable> table;
  ASSERT_TRUE(OpenTable(table).ok());
  Status s = Status::Ok();
  const Nanos t0 = SystemClock().Now();
  // The host goes silent once 3 moves completed: past the handshake however many resends the
  // emulated UART needed (a count of lines was not: the handshake once used up 60), well before
  // 80 moves end.
  for (int i = 1; i <= 80 && s.ok(); ++i) {
    s = table->MoveTo(10.0 * (i % 36));
    Nanos settled = 0;
    if (s.ok()) s = table->WaitSettled(settled);
  }
  const double seconds = static_cast<double>(SystemClock().Now() - t0) / 1e9;
  ASSERT_FALSE(s.ok()) << "the board went silent mid-scan";
  EXPECT_EQ(s.code(), Code::kFault) << s.ToString();
  EXPECT_LT(seconds, 90.0);
}

TEST(GuestGrbl, AlarmMidScanIsReported) {
  REQUIRE_GRBL_CASE("alarm");
  std::unique_ptr<GrblTurntable> table;
  ASSERT_TRUE(OpenTable(table).ok());
  Status s = Status::Ok();
  int stop = 0;
  while (s.ok() && stop < 10) {
    ++stop;
    s = table->MoveTo(20.0 * stop);
    Nanos settled = 0;
    if (s.ok()) s = table->WaitSettled(settled);
  }
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(stop, 3) << "the host raises the alarm during the third move";
  EXPECT_NE(s.ToString().find("ALARM"), std::string::npos) << s.ToString();
}

}  // namespace
}  // namespace er::hal
