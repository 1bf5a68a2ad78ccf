// GrblTurntable against the GRBL simulator over a real pseudo-terminal, opened through the
// libserial backend: both ends are real termios, every byte crosses the kernel's tty layer.
#include "hal/grbl/grbl_turntable.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "common/log.h"
#include "hal/rig_devices.h"
#include "hal/serial/libserial_port.h"
#include "hal/sim/grbl_sim.h"

namespace er::hal {
namespace {

TurntableConfig TableConfig() {
  TurntableConfig t;
  t.backend = "grbl";
  t.steps_per_rev = 200;
  t.microsteps = 16;
  t.gear_ratio = 1.0;
  t.units_per_degree = 1.0;
  t.max_speed_dps = 720.0;  // 30 degrees in 42 ms: fast tests, yet motion takes measurable time
  t.accel_dps2 = 1000.0;
  t.settle_ms = 5.0;
  t.timeout_ms = 3000.0;
  return t;
}

// Short timeouts keep each fault case well under a second.
GrblOptions FastOptions() {
  GrblOptions o;
  o.reply_timeout_ms = 100.0;
  o.retries = 3;
  o.poll_ms = 5.0;
  o.reset_timeout_ms = 300.0;
  return o;
}

sim::GrblSimOptions BoardFor(const TurntableConfig& t) {
  sim::GrblSimOptions b;
  b.steps_per_unit = t.steps_per_rev * t.microsteps * t.gear_ratio / (360.0 * t.units_per_degree);
  b.max_rate = t.max_speed_dps * t.units_per_degree * 60.0;
  b.accel = t.accel_dps2;
  b.homing_enabled = t.homing;
  return b;
}

struct Rig {
  std::unique_ptr<sim::GrblSim> board;
  std::unique_ptr<GrblTurntable> table;
};

Status OpenRig(const sim::GrblSimOptions& board, const TurntableConfig& t, const GrblOptions& o,
               Rig& rig) {
  ER_RETURN_IF_ERROR(sim::GrblSim::Start(board, rig.board));
  std::unique_ptr<LibSerialPort> port;
  ER_RETURN_IF_ERROR(LibSerialPort::Open(rig.board->SlavePath(), SerialPortOptions{}, port));
  rig.table = std::make_unique<GrblTurntable>(t, o, std::move(port), SystemClock());
  return rig.table->Open();
}

double Ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Runs a scan of `count` stops `step` degrees apart, checking each stop against the board's
// true position. Returns how long it took.
double Scan(Rig& rig, int count, double step, double work_offset = 0.0) {
  const auto t0 = std::chrono::steady_clock::now();
  Nanos last_settled = 0;
  for (int i = 1; i <= count; ++i) {
    const double target = i * step;
    const auto before = std::chrono::steady_clock::now();
    Status s = rig.table->MoveTo(target);
    EXPECT_TRUE(s.ok()) << "stop " << i << ": " << s.ToString();
    if (!s.ok()) break;
    Nanos settled = 0;
    s = rig.table->WaitSettled(settled);
    EXPECT_TRUE(s.ok()) << "stop " << i << ": " << s.ToString();
    if (!s.ok()) break;
    const double elapsed = Ms(before, std::chrono::steady_clock::now());
    // The table counts as settled only after the travel itself and the settle time.
    EXPECT_GE(elapsed, 0.9 * step / 720.0 * 1000.0 + 5.0) << "stop " << i;
    EXPECT_GT(settled, last_settled);
    last_settled = settled;
    EXPECT_NEAR(rig.table->MeasuredAngle(), target, 0.01) << "stop " << i;
    EXPECT_NEAR(rig.board->Position() - work_offset, target, 0.01) << "stop " << i;
  }
  return Ms(t0, std::chrono::steady_clock::now());
}

TEST(GrblTurntable, HandshakeReadsBannerAndSettings) {
  const TurntableConfig t = TableConfig();
  Rig rig;
  Status s = OpenRig(BoardFor(t), t, FastOptions(), rig);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(rig.table->Version(), "1.1h");
  ASSERT_TRUE(rig.table->Settings().count(100));
  EXPECT_NEAR(rig.table->Settings().at(100), 3200.0 / 360.0, 1e-3);
  EXPECT_NEAR(rig.table->Settings().at(110), 720.0 * 60.0, 1e-6);
  EXPECT_GE(rig.board->GetCounters().resets, 1);  // the driver reset the board (0x18 on a pty)
  EXPECT_EQ(rig.table->Home().code(), Code::kUnsupported);  // homing off in the config
  EXPECT_NEAR(rig.table->MeasuredAngle(), 0.0, 1e-9);
}

TEST(GrblTurntable, StrictSettingsRejectAMismatchedBoard) {
  const TurntableConfig t = TableConfig();
  sim::GrblSimOptions board = BoardFor(t);
  board.steps_per_unit *= 2;  // e.g. the driver's microstepping changed, the board's $100 not
  GrblOptions o = FastOptions();
  o.strict_settings = true;
  Rig rig;
  Status s = OpenRig(board, t, o, rig);
  EXPECT_EQ(s.code(), Code::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("$100"), std::string::npos) << s.ToString();
}

TEST(GrblTurntable, MovesSettleAtTheRightAngles) {
  const TurntableConfig t = TableConfig();
  Rig rig;
  ASSERT_TRUE(OpenRig(BoardFor(t), t, FastOptions(), rig).ok());
  const double ms = Scan(rig, 12, 30.0);
  // And back down: direction changes are moves like any other.
  ASSERT_TRUE(rig.table->MoveTo(15.0).ok());
  EXPECT_NEAR(rig.board->Position(), 15.0, 0.01);
  const GrblTurntable::Stats st = rig.table->GetStats();
  EXPECT_EQ(st.resends, 0);  // a clean link needs no help
  EXPECT_EQ(st.garbled_lines, 0);
  std::printf("[ figures ] clean 12-stop scan: %.0f ms\n", ms);
}

TEST(GrblTurntable, WorkOffsetIsTheTableFrame) {
  const TurntableConfig t = TableConfig();
  sim::GrblSimOptions board = BoardFor(t);
  board.g54 = 5.0;  // a G54 offset set on the board: G90 moves are in work coordinates
  Rig rig;
  ASSERT_TRUE(OpenRig(board, t, FastOptions(), rig).ok());
  Scan(rig, 3, 20.0, 5.0);
}

TEST(GrblTurntable, HomingClearsTheBootAlarm) {
  TurntableConfig t = TableConfig();
  t.homing = true;
  sim::GrblSimOptions board = BoardFor(t);
  board.start_position = 37.5;  // wherever the table was left
  board.home_position = -1.0;   // GRBL's pull-off leaves the machine off zero
  Rig rig;
  Status s = OpenRig(board, t, FastOptions(), rig);
  ASSERT_TRUE(s.ok()) << s.ToString();
  // Booted alarmed with homing on: no $X behind the user's back, G-code is locked out.
  s = rig.table->MoveTo(10.0);
  EXPECT_EQ(s.code(), Code::kFault);
  EXPECT_NE(s.message().find("error:9"), std::string::npos) << s.ToString();
  s = rig.table->Home();
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_NEAR(rig.table->MeasuredAngle(), 0.0, 1e-9);
  ASSERT_TRUE(rig.table->MoveTo(30.0).ok());
  EXPECT_NEAR(rig.table->MeasuredAngle(), 30.0, 0.01);
  EXPECT_NEAR(rig.board->Position(), 29.0, 0.01);  // table 0 is the home position
}

TEST(GrblTurntable, ByteLossIsRiddenOutByRetries) {
  const TurntableConfig t = TableConfig();
  sim::GrblSimOptions board = BoardFor(t);
  board.drop_probability = 0.01;  // both directions
  board.seed = 3;
  GrblOptions o = FastOptions();
  o.retries = 6;
  Rig rig;
  Status s = OpenRig(board, t, o, rig);
  ASSERT_TRUE(s.ok()) << s.ToString();
  const double ms = Scan(rig, 12, 30.0);
  const GrblTurntable::Stats st = rig.table->GetStats();
  EXPECT_GT(rig.board->GetCounters().bytes_dropped, 0);
  EXPECT_GT(st.lost_replies + st.garbled_lines + st.resends, 0);
  std::printf("[ figures ] 1%% byte loss: 12 stops in %.0f ms, %d bytes dropped, %d resends, "
              "%d lost replies, %d damaged lines, %d re-issued moves, %d runaways stopped\n",
              ms, rig.board->GetCounters().bytes_dropped, st.resends, st.lost_replies,
              st.garbled_lines, st.reissued_moves, st.runaways);
}

TEST(GrblTurntable, GarbledLinesAreDetectedAndRetried) {
  const TurntableConfig t = TableConfig();
  sim::GrblSimOptions board = BoardFor(t);
  board.garble_probability = 0.1;
  board.seed = 5;
  GrblOptions o = FastOptions();
  o.retries = 6;
  Rig rig;
  Status s = OpenRig(board, t, o, rig);
  ASSERT_TRUE(s.ok()) << s.ToString();
  const double ms = Scan(rig, 12, 30.0);
  const GrblTurntable::Stats st = rig.table->GetStats();
  EXPECT_GT(rig.board->GetCounters().lines_garbled, 0);
  EXPECT_GT(st.garbled_lines, 0);
  std::printf("[ figures ] 10%% garbled lines: 12 stops in %.0f ms, %d garbled, %d caught as "
              "unparsable, %d resends\n",
              ms, rig.board->GetCounters().lines_garbled, st.garbled_lines, st.resends);
}

TEST(GrblTurntable, SilenceMidMoveIsAFaultNotAHang) {
  const TurntableConfig t = TableConfig();
  Rig rig;
  sim::GrblSimOptions board = BoardFor(t);
  ASSERT_TRUE(OpenRig(board, t, FastOptions(), rig).ok());
  ASSERT_TRUE(rig.table->MoveTo(30.0).ok());
  rig.board->SetSilent(true);
  const auto t0 = std::chrono::steady_clock::now();
  Status s = rig.table->MoveTo(200.0);
  const double ms = Ms(t0, std::chrono::steady_clock::now());
  EXPECT_EQ(s.code(), Code::kFault) << s.ToString();
  EXPECT_NE(s.message().find("stopped answering"), std::string::npos) << s.ToString();
  // ok timeout, then retries+1 unanswered status queries of 100 ms each, and no more.
  EXPECT_LT(ms, 100.0 * (FastOptions().retries + 2) + 150.0);
  std::printf("[ figures ] silent board detected in %.0f ms\n", ms);
}

TEST(GrblTurntable, SilenceAfterNLinesWhileMoving) {
  const TurntableConfig t = TableConfig();
  Rig rig;
  ASSERT_TRUE(OpenRig(BoardFor(t), t, FastOptions(), rig).ok());
  // The board dies once the next move's command and barrier have arrived: mid-move, while the
  // driver polls.
  rig.board->SilenceAfterLines(2);
  const auto t0 = std::chrono::steady_clock::now();
  Status s = rig.table->MoveTo(300.0);
  const double ms = Ms(t0, std::chrono::steady_clock::now());
  EXPECT_EQ(s.code(), Code::kFault) << s.ToString();
  EXPECT_NE(s.message().find("stopped answering"), std::string::npos) << s.ToString();
  EXPECT_TRUE(rig.board->GetCounters().silent);
  EXPECT_LT(ms, 100.0 * (FastOptions().retries + 1) + 150.0);
  std::printf("[ figures ] board silent mid-move: fault after %.0f ms (%s)\n", ms,
              s.message().c_str());
}

TEST(GrblTurntable, SilenceAfterNMovesFromTheSpec) {
  const TurntableConfig t = TableConfig();
  sim::GrblSimOptions b = BoardFor(t);
  ASSERT_TRUE(sim::ParseGrblSimSpec("sim:grbl?silent_after_moves=2&seed=3", b).ok());
  EXPECT_EQ(b.silent_after_moves, 2);
  Rig rig;
  ASSERT_TRUE(OpenRig(b, t, FastOptions(), rig).ok());
  // Two moves complete and settle; the board dies as the second ends, so the third faults.
  Status s = Status::Ok();
  int settled_moves = 0;
  for (int i = 1; i <= 4 && s.ok(); ++i) {
    s = rig.table->MoveTo(20.0 * i);
    Nanos settled = 0;
    if (s.ok()) s = rig.table->WaitSettled(settled);
    if (s.ok()) ++settled_moves;
  }
  EXPECT_EQ(s.code(), Code::kFault) << s.ToString();
  EXPECT_LE(settled_moves, 2);
  EXPECT_GE(settled_moves, 1);
  EXPECT_EQ(rig.board->GetCounters().moves_completed, 2);
  EXPECT_TRUE(rig.board->GetCounters().silent);
}

TEST(GrblTurntable, AlarmMidScanIsAFaultNamingTheAlarm) {
  const TurntableConfig t = TableConfig();
  sim::GrblSimOptions board = BoardFor(t);
  board.alarm_after_moves = 3;
  board.alarm_code = 1;
  Rig rig;
  ASSERT_TRUE(OpenRig(board, t, FastOptions(), rig).ok());
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(rig.table->MoveTo(30.0 * i).ok()) << i;
  const auto t0 = std::chrono::steady_clock::now();
  Status s = rig.table->MoveTo(120.0);
  const double ms = Ms(t0, std::chrono::steady_clock::now());
  EXPECT_EQ(s.code(), Code::kFault) << s.ToString();
  EXPECT_NE(s.message().find("ALARM:1"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("hard limit"), std::string::npos) << s.ToString();
  // Stopped on the (simulated) limit switch halfway, and the driver knows where.
  EXPECT_NEAR(rig.board->Position(), 105.0, 0.01);
  EXPECT_NEAR(rig.table->MeasuredAngle(), 105.0, 0.01);
  EXPECT_NE(s.message().find("stopped at 105.000 deg"), std::string::npos) << s.ToString();
  // Latched: no further motion until a reset.
  EXPECT_EQ(rig.table->MoveTo(0.0).code(), Code::kFault);
  std::printf("[ figures ] ALARM:1 mid-move reported %.0f ms after the move began\n", ms);
  // Recovery: halt + enable resets the board; with homing off the driver unlocks it.
  rig.table->Halt();
  s = rig.table->Enable(true);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_TRUE(rig.table->MoveTo(90.0).ok());
  EXPECT_NEAR(rig.board->Position(), 90.0, 0.01);
}

TEST(GrblTurntable, HaltStopsAMoveAtOnce) {
  const TurntableConfig t = TableConfig();
  Rig rig;
  ASSERT_TRUE(OpenRig(BoardFor(t), t, FastOptions(), rig).ok());
  Status result;
  std::thread mover([&] { result = rig.table->MoveTo(300.0); });  // ~420 ms of travel
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  const auto t0 = std::chrono::steady_clock::now();
  rig.table->Halt();
  mover.join();
  const double ms = Ms(t0, std::chrono::steady_clock::now());
  EXPECT_EQ(result.code(), Code::kAborted) << result.ToString();
  EXPECT_LT(ms, 50.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double stopped = rig.board->Position();
  EXPECT_GT(stopped, 10.0);
  EXPECT_LT(stopped, 150.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_NEAR(rig.board->Position(), stopped, 1e-9);  // not creeping on
  EXPECT_EQ(rig.table->MoveTo(0.0).code(), Code::kAborted);  // latched until Enable(true)
  Status s = rig.table->Enable(true);  // resets the board (and unlocks it if it alarmed)
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_TRUE(rig.table->MoveTo(0.0).ok());
  EXPECT_NEAR(rig.board->Position(), 0.0, 0.01);
}

TEST(GrblTurntable, FactoryStartsTheSimulatorForASimPort) {
  RigConfig c;
  ASSERT_TRUE(LoadRigConfig(ER_SOURCE_DIR "/rig-config/sim.json", c).ok());
  c.turntable = TableConfig();
  c.turntable.port = "sim:grbl?seed=2";
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(c, clock, d);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_NE(d.turntable, nullptr);
  EXPECT_NE(d.turntable->Name().find("/dev/pts/"), std::string::npos) << d.turntable->Name();
  ASSERT_TRUE(d.turntable->MoveTo(45.0).ok());
  Nanos settled = 0;
  ASSERT_TRUE(d.turntable->WaitSettled(settled).ok());
  EXPECT_NEAR(d.turntable->MeasuredAngle(), 45.0, 0.01);
}

TEST(GrblTurntable, FactoryRejectsBadSimOptionsAndMissingPorts) {
  RigConfig c;
  ASSERT_TRUE(LoadRigConfig(ER_SOURCE_DIR "/rig-config/sim.json", c).ok());
  c.turntable = TableConfig();
  c.turntable.port = "sim:grbl?bogus=1";
  VirtualClock clock;
  RigDevices d;
  Status s = OpenRigDevices(c, clock, d);
  EXPECT_EQ(s.code(), Code::kInvalidArgument);
  EXPECT_NE(s.message().find("$.turntable"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("bogus"), std::string::npos) << s.ToString();
  c.turntable.port = "/dev/eigenrig-no-such-tty";
  s = OpenRigDevices(c, clock, d);
  EXPECT_EQ(s.code(), Code::kNotFound) << s.ToString();
  EXPECT_NE(s.message().find("/dev/eigenrig-no-such-tty"), std::string::npos) << s.ToString();
}

TEST(GrblTurntable, ExampleConfigLoads) {
  RigConfig c;
  Status s = LoadRigConfig(ER_SOURCE_DIR "/rig-config/grbl.json", c);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(c.turntable.backend, "grbl");
  EXPECT_EQ(c.turntable.port, "/dev/ttyUSB0");
}

}  // namespace
}  // namespace er::hal
