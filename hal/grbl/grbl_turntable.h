#pragma once
// A rotary table on a GRBL 1.1 motion board over a serial port. One command is in flight at a
// time and every exchange has a timeout: queries (`?`, `$$`, `$#`) are resent when their reply
// is lost; a motion command that got no `ok` is never blindly resent — the driver first asks
// where the table is. A move counts as done after the `G4 P0.01` barrier's `ok` (GRBL sends it
// only once the planner is empty) and two agreeing `<Idle|...>` reports at the target.
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "common/clock.h"
#include "common/rig_config.h"
#include "hal/grbl/grbl_protocol.h"
#include "hal/serial_port.h"
#include "hal/turntable.h"

namespace er::hal {

struct GrblOptions {
  double reply_timeout_ms = 1000.0;  // a reply (ok, error, status) later than this counts as lost
  int retries = 3;                   // resends of one exchange before the board counts as gone
  double poll_ms = 50.0;             // status query period while the table moves
  double reset_timeout_ms = 4000.0;  // banner after a DTR reset (Arduino boards boot in ~2 s)
  double tolerance_deg = 0.01;       // a settled table is within this of its target
  double settings_tolerance = 0.01;  // relative mismatch of $100/$110/$120 worth reporting
  bool strict_settings = false;      // a mismatched setting fails Open() instead of warning
  bool dtr_reset = true;             // reset by DTR first when the port has one, then 0x18
  Status Check() const;
};

class GrblTurntable final : public Turntable {
 public:
  // The config is trusted (validated at load); call Open() before anything else.
  GrblTurntable(const TurntableConfig& config, const GrblOptions& options,
                std::unique_ptr<SerialPort> port, Clock& clock);

  // Reset and banner, settings check, work offsets, and `$X` when the board starts alarmed and
  // homing is off (with homing on, Home() clears the alarm).
  Status Open();

  std::string Name() const override;
  // GRBL drives its own enable line ($1); Enable(true) after Halt() resets and re-opens.
  Status Enable(bool on) override;
  // `$H`; kUnsupported when the config has homing off.
  Status Home() override;
  Status MoveTo(double angle_deg) override;
  Status WaitSettled(Nanos& settled_ns) override;
  double MeasuredAngle() const override;
  // Feed hold, then soft reset (GRBL reports ALARM:3 after a reset in motion). Any thread.
  void Halt() override;

  const std::string& Version() const { return version_; }
  const std::map<int, double>& Settings() const { return settings_; }
  // How often the link needed help, for logs and tests.
  struct Stats {
    int resends = 0;        // commands or queries sent again
    int lost_replies = 0;   // exchanges that timed out
    int garbled_lines = 0;  // lines that did not parse
    int reissued_moves = 0; // moves sent again because the table stopped off target
    int runaways = 0;       // moves stopped because the board ran a damaged command
  };
  Stats GetStats() const;

 private:
  struct Reply {
    bool ok = false;
    int error = 0;  // error:N, 0 when none
    std::vector<grbl::Line> lines;  // settings, messages before the ok
  };
  Status Send(const std::string& line);
  Status Realtime(char c);
  // Next meaningful line; handles status reports and notes alarms on the way.
  Status Next(Nanos timeout, grbl::Line& out);
  void Drain();
  // Writes `cmd` and reads to its ok / error:N; kTimeout when neither came; kFault on ALARM.
  // `needs_lines`: the reply carries lines before its ok, so a bare ok is a stale one.
  Status Exchange(const std::string& cmd, Nanos timeout, Reply& reply, bool needs_lines = false);
  // `?` with resends; kFault when the board does not answer at all.
  Status Query(grbl::StatusReport& out);
  // Two agreeing reports in a row: a dropped byte can fake a valid-looking position.
  Status QueryConfirmed(grbl::StatusReport& out);
  Status MoveToLocked(double angle_deg);
  Status HomeLocked();
  Status ResetAndBanner(bool allow_dtr);
  Status ReadSettings();
  Status CheckSettings();
  Status ReadOffsets();
  Status UnlockIfAlarmed();
  Status SendMotion(const std::string& cmd, double target);
  // Ok with at_target false: stopped elsewhere (send the move again); error: fault / abort.
  Status WaitMotion(double from, double target, bool& at_target);
  // Feed hold, reset once held, unlock: stops a move the board got wrong.
  Status StopRunaway(const std::string& why);
  Status AlarmFault(int code) const;
  double AxisPos(const grbl::StatusReport& s) const;   // board work position of our axis, units
  double TablePos(const grbl::StatusReport& s) const;  // table position in units, 0 at home
  bool AtTarget(double pos, double target) const;

  TurntableConfig config_;
  GrblOptions options_;
  std::unique_ptr<SerialPort> port_;
  Clock& clock_;
  int axis_ = 0;
  std::string version_;
  std::map<int, double> settings_;
  std::vector<double> wco_;     // the board's work coordinate offset (MPos - WPos)
  double home_units_ = 0;        // board work position of table 0 (set by Home())
  std::mutex move_mu_;
  std::atomic<bool> halted_{false};
  std::atomic<double> position_units_{0.0};
  std::atomic<int> alarm_{0};  // last ALARM:N seen since the last reset
  bool opened_ = false;
  bool move_done_ = false;
  double target_units_ = 0;
  Nanos idle_ns_ = 0;
  Nanos last_rx_ns_ = 0;
  mutable std::mutex stats_mu_;
  Stats stats_;
};

}  // namespace er::hal
