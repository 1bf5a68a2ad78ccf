#include "hal/grbl/grbl_turntable.h"

#include <cmath>
#include <cstdio>
#include <set>

#include "common/log.h"

namespace er::hal {
namespace {

using grbl::Line;
using grbl::LineKind;

// Serial timeouts run on real time whatever clock the rig uses: bytes on a wire do not wait for
// a virtual clock. The rig's clock only stamps and times the settle.
Nanos LinkNow() { return SystemClock().Now(); }

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

Status GrblOptions::Check() const {
  if (!(reply_timeout_ms > 0)) return {Code::kInvalidArgument, "reply_timeout_ms must be > 0"};
  if (retries < 0 || retries > 100) return {Code::kInvalidArgument, "retries must be 0..100"};
  if (!(poll_ms > 0)) return {Code::kInvalidArgument, "poll_ms must be > 0"};
  if (!(reset_timeout_ms > 0)) return {Code::kInvalidArgument, "reset_timeout_ms must be > 0"};
  if (!(tolerance_deg > 0)) return {Code::kInvalidArgument, "tolerance_deg must be > 0"};
  if (!(settings_tolerance >= 0)) return {Code::kInvalidArgument, "settings_tolerance must be >= 0"};
  return Status::Ok();
}

GrblTurntable::GrblTurntable(const TurntableConfig& config, const GrblOptions& options,
                             std::unique_ptr<SerialPort> port, Clock& clock)
    : config_(config),
      options_(options),
      port_(std::move(port)),
      clock_(clock),
      axis_(grbl::AxisIndex(config.axis)) {
  if (axis_ < 0) axis_ = 0;
  wco_.assign(6, 0.0);
}

std::string GrblTurntable::Name() const { return "grbl-turntable(" + port_->Name() + ")"; }

GrblTurntable::Stats GrblTurntable::GetStats() const {
  std::lock_guard<std::mutex> lock(stats_mu_);
  return stats_;
}

double GrblTurntable::MeasuredAngle() const {
  return position_units_.load() / config_.units_per_degree;
}

Status GrblTurntable::Send(const std::string& line) {
  Log("grbl")->trace("{} > {}", port_->Name(), line);
  return port_->Write(line + "\n");
}

Status GrblTurntable::Realtime(char c) { return port_->Write(std::string(1, c)); }

double GrblTurntable::AxisPos(const grbl::StatusReport& s) const {
  const std::size_t i = static_cast<std::size_t>(axis_);
  if (!s.wpos.empty()) return i < s.wpos.size() ? s.wpos[i] : 0.0;
  return (i < s.mpos.size() ? s.mpos[i] : 0.0) - wco_[i];
}

double GrblTurntable::TablePos(const grbl::StatusReport& s) const {
  return AxisPos(s) - home_units_;
}

bool GrblTurntable::AtTarget(double pos, double target) const {
  // GRBL prints 3 decimals and moves in whole steps: never ask for better than that.
  double tol = options_.tolerance_deg * config_.units_per_degree;
  auto steps = settings_.find(100 + axis_);
  if (steps != settings_.end() && steps->second > 0) tol = std::max(tol, 1.01 / steps->second);
  return std::abs(pos - target) <= std::max(tol, 0.0015);
}

Status GrblTurntable::AlarmFault(int code) const {
  if (code <= 0) return {Code::kFault, "GRBL board is in alarm state"};
  return {Code::kFault, "GRBL ALARM:" + std::to_string(code) + " (" + grbl::AlarmMeaning(code) + ")"};
}

Status GrblTurntable::Next(Nanos timeout, Line& out) {
  const Nanos deadline = LinkNow() + timeout;
  for (;;) {
    const Nanos left = deadline - LinkNow();
    if (left <= 0) return {Code::kTimeout, "no reply"};
    std::string text;
    Status s = port_->ReadLine(text, left);
    if (!s.ok()) return s;
    last_rx_ns_ = LinkNow();
    Log("grbl")->trace("{} < {}", port_->Name(), text);
    out = grbl::ParseLine(text);
    switch (out.kind) {
      case LineKind::kEmpty:
        continue;
      case LineKind::kUnknown: {
        std::lock_guard<std::mutex> lock(stats_mu_);
        ++stats_.garbled_lines;
        Log("grbl")->debug("{}: ignoring unparsable line \"{}\"", port_->Name(), text);
        continue;
      }
      case LineKind::kAlarm:
        alarm_ = out.code;
        Log("grbl")->error("{}: ALARM:{} ({})", port_->Name(), out.code,
                           grbl::AlarmMeaning(out.code));
        return Status::Ok();
      case LineKind::kStatus:
        for (std::size_t i = 0; i < out.status.wco.size() && i < wco_.size(); ++i)
          wco_[i] = out.status.wco[i];
        position_units_ = TablePos(out.status);
        return Status::Ok();
      default:
        return Status::Ok();
    }
  }
}

void GrblTurntable::Drain() {
  Line l;
  for (int i = 0; i < 256 && Next(Ms(1), l).ok(); ++i) {
  }
}

Status GrblTurntable::Exchange(const std::string& cmd, Nanos timeout, Reply& reply,
                               bool needs_lines) {
  reply = Reply{};
  ER_RETURN_IF_ERROR(Send(cmd));
  const Nanos deadline = LinkNow() + timeout;
  for (;;) {
    Line l;
    Status s = Next(deadline - LinkNow(), l);
    if (s.code() == Code::kTimeout) {
      std::lock_guard<std::mutex> lock(stats_mu_);
      ++stats_.lost_replies;
      return {Code::kTimeout, "no reply to \"" + cmd + "\" in " + Fixed(ToMs(timeout), 0) + " ms"};
    }
    ER_RETURN_IF_ERROR(s);
    // A reply that must carry lines ($$, $#) cannot end with a bare ok: that one is stale (an
    // earlier command's, delayed past a drain).
    if (l.kind == LineKind::kOk && !(needs_lines && reply.lines.empty())) {
      reply.ok = true;
      return Status::Ok();
    }
    if (l.kind == LineKind::kError) {
      reply.error = l.code;
      return Status::Ok();
    }
    if (l.kind == LineKind::kAlarm) return AlarmFault(l.code);
    if (l.kind == LineKind::kSetting || l.kind == LineKind::kMessage) reply.lines.push_back(l);
  }
}

Status GrblTurntable::Query(grbl::StatusReport& out) {
  const Nanos timeout = Ms(options_.reply_timeout_ms);
  const Nanos start = LinkNow();
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    if (halted_) return {Code::kAborted, "halted"};
    if (attempt > 0) {
      std::lock_guard<std::mutex> lock(stats_mu_);
      ++stats_.resends;
    }
    ER_RETURN_IF_ERROR(Realtime(grbl::kStatusQuery));
    const Nanos deadline = LinkNow() + timeout;
    for (;;) {
      Line l;
      Status s = Next(deadline - LinkNow(), l);
      if (s.code() == Code::kTimeout) break;
      ER_RETURN_IF_ERROR(s);
      if (l.kind == LineKind::kAlarm) return AlarmFault(l.code);
      if (l.kind == LineKind::kStatus) {
        out = l.status;
        return Status::Ok();
      }
    }
  }
  return {Code::kFault, "GRBL board on " + port_->Name() + " stopped answering: no status reply to " +
                            std::to_string(options_.retries + 1) + " queries in " +
                            Fixed(ToMs(LinkNow() - start), 0) + " ms"};
}

Status GrblTurntable::QueryConfirmed(grbl::StatusReport& out) {
  grbl::StatusReport prev;
  for (int i = 0; i <= options_.retries + 1; ++i) {
    grbl::StatusReport st;
    ER_RETURN_IF_ERROR(Query(st));
    if (i > 0 && st.state == prev.state && std::abs(TablePos(st) - TablePos(prev)) < 1e-6) {
      out = st;
      return Status::Ok();
    }
    prev = st;
  }
  return {Code::kFault, "status reports from GRBL on " + port_->Name() +
                            " keep disagreeing (a damaged link, or the table is moving)"};
}

Status GrblTurntable::ResetAndBanner(bool allow_dtr) {
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    if (attempt > 0) {
      std::lock_guard<std::mutex> lock(stats_mu_);
      ++stats_.resends;
    }
    Nanos timeout = Ms(options_.reply_timeout_ms);
    bool dtr = false;
    if (allow_dtr && attempt == 0 && options_.dtr_reset) {
      Status s = port_->Reset();
      if (s.ok()) {
        dtr = true;
        timeout = Ms(options_.reset_timeout_ms);
      } else if (s.code() != Code::kUnsupported) {
        return s;
      }
    }
    ER_RETURN_IF_ERROR(port_->Flush());
    if (!dtr) ER_RETURN_IF_ERROR(Realtime(grbl::kSoftReset));
    const Nanos deadline = LinkNow() + timeout;
    for (;;) {
      Line l;
      Status s = Next(deadline - LinkNow(), l);
      if (s.code() == Code::kTimeout) break;
      ER_RETURN_IF_ERROR(s);
      if (l.kind == LineKind::kBanner) {
        version_ = l.text;
        alarm_ = 0;
        Drain();  // "[MSG:'$H'|'$X' to unlock]" and the like
        Log("grbl")->info("{}: Grbl {}", port_->Name(), version_);
        return Status::Ok();
      }
    }
  }
  return {Code::kFault, "no GRBL banner from " + port_->Name() + " after " +
                            std::to_string(options_.retries + 1) + " resets (is it a GRBL board?)"};
}

Status GrblTurntable::ReadSettings() {
  // Only these matter. GRBL has no checksums and a dropped byte can turn "$110=500" into a
  // valid-looking "$110=50", so each must read the same in two `$$` replies.
  const std::vector<int> wanted = {10, 20, 21, 22, 100 + axis_, 110 + axis_, 120 + axis_};
  std::map<int, double> last;
  std::set<int> confirmed;
  auto missing = [&] {
    for (int k : wanted)
      if (!confirmed.count(k)) return k;
    return -1;
  };
  for (int attempt = 0; attempt <= options_.retries + 1; ++attempt) {
    if (attempt > 1) {
      (void)Send("");  // ends a line the board may hold half-received
      Drain();
      std::lock_guard<std::mutex> lock(stats_mu_);
      ++stats_.resends;
    }
    Reply r;
    Status s = Exchange("$$", Ms(options_.reply_timeout_ms), r, true);
    if (!s.ok() && s.code() != Code::kTimeout) return s;
    for (const Line& l : r.lines) {
      if (l.kind != LineKind::kSetting) continue;
      auto it = last.find(l.code);
      if (it != last.end() && it->second == l.value) {
        confirmed.insert(l.code);
        settings_[l.code] = l.value;
      }
      last[l.code] = l.value;
    }
    if (missing() < 0) return Status::Ok();
  }
  return {Code::kFault, "GRBL on " + port_->Name() + " did not report setting $" +
                            std::to_string(missing()) + " consistently in " +
                            std::to_string(options_.retries + 2) + " tries of $$"};
}

Status GrblTurntable::CheckSettings() {
  auto log = Log("grbl");
  const double upd = config_.units_per_degree;
  const double steps_per_unit = settings_[100 + axis_];
  const double max_rate = settings_[110 + axis_];  // units/min
  const double accel = settings_[120 + axis_];     // units/s^2
  const double expect_steps = static_cast<double>(config_.steps_per_rev) * config_.microsteps *
                              config_.gear_ratio / (360.0 * upd);
  log->info("{}: ${}={} steps/unit (config expects {:.4f}), ${}={} units/min, ${}={} units/s^2, "
            "$20={} $21={} $22={} $10={}",
            port_->Name(), 100 + axis_, steps_per_unit, expect_steps, 110 + axis_, max_rate,
            120 + axis_, accel, settings_[20], settings_[21], settings_[22], settings_[10]);
  std::vector<std::string> problems;
  const double tol = options_.settings_tolerance;
  if (std::abs(steps_per_unit - expect_steps) > tol * expect_steps)
    problems.push_back("$" + std::to_string(100 + axis_) + "=" + Fixed(steps_per_unit, 3) +
                       " steps/unit, but steps_per_rev x microsteps x gear_ratio / (360 x "
                       "units_per_degree) = " + Fixed(expect_steps, 3));
  const double feed = config_.max_speed_dps * upd * 60.0;
  if (max_rate < feed * (1 - tol))
    problems.push_back("$" + std::to_string(110 + axis_) + "=" + Fixed(max_rate, 1) +
                       " units/min caps the configured " + Fixed(feed, 1));
  if (accel < config_.accel_dps2 * upd * (1 - tol))
    log->info("{}: board acceleration {} units/s^2 is below the configured {} (board's wins)",
              port_->Name(), accel, config_.accel_dps2 * upd);
  if (config_.homing && settings_[22] == 0)
    return {Code::kInvalidArgument, "$.turntable.homing is on but the board has homing off ($22=0)"};
  for (const std::string& p : problems) {
    if (options_.strict_settings) return {Code::kInvalidArgument, "GRBL settings: " + p};
    log->warn("{}: {}", port_->Name(), p);
  }
  return Status::Ok();
}

Status GrblTurntable::ReadOffsets() {
  std::vector<double> previous;
  for (int attempt = 0; attempt <= options_.retries + 1; ++attempt) {
    Reply r;
    Status s = Exchange("$#", Ms(options_.reply_timeout_ms), r, true);
    if (!s.ok() && s.code() != Code::kTimeout) return s;
    std::vector<double> g54, g92;
    for (const Line& l : r.lines) {
      auto off = grbl::ParseOffset(l.text);
      if (!off) continue;
      if (off->first == "G54") g54 = off->second;
      if (off->first == "G92") g92 = off->second;
    }
    // GRBL resets to G54; its work offset is G54 + G92. Two agreeing replies, as for $$.
    if (r.ok && !g54.empty() && !g92.empty()) {
      std::vector<double> wco(wco_.size(), 0.0);
      for (std::size_t i = 0; i < wco.size(); ++i)
        wco[i] = (i < g54.size() ? g54[i] : 0) + (i < g92.size() ? g92[i] : 0);
      if (wco == previous) {
        wco_ = wco;
        return Status::Ok();
      }
      previous = wco;
      continue;
    }
    (void)Send("");
    Drain();
    std::lock_guard<std::mutex> lock(stats_mu_);
    ++stats_.resends;
  }
  return {Code::kFault, "GRBL on " + port_->Name() + " did not report its work offsets ($#)"};
}

Status GrblTurntable::UnlockIfAlarmed() {
  grbl::StatusReport st;
  ER_RETURN_IF_ERROR(Query(st));
  if (st.state != "Alarm") return Status::Ok();
  if (config_.homing) {
    Log("grbl")->info("{}: board is alarmed; Home() ($H) will clear it", port_->Name());
    return Status::Ok();
  }
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    Reply r;
    Status s = Exchange("$X", Ms(options_.reply_timeout_ms), r);
    if (!s.ok() && s.code() != Code::kTimeout) return s;
    ER_RETURN_IF_ERROR(Query(st));
    if (st.state != "Alarm") {
      Log("grbl")->warn("{}: board was alarmed; unlocked with $X (homing is off)",
                        port_->Name());
      return Status::Ok();
    }
  }
  return {Code::kFault, "GRBL on " + port_->Name() + " stays in alarm after $X"};
}

Status GrblTurntable::Open() {
  ER_RETURN_IF_ERROR(options_.Check());
  std::lock_guard<std::mutex> lock(move_mu_);
  ER_RETURN_IF_ERROR(ResetAndBanner(true));
  ER_RETURN_IF_ERROR(ReadSettings());
  ER_RETURN_IF_ERROR(CheckSettings());
  ER_RETURN_IF_ERROR(ReadOffsets());
  ER_RETURN_IF_ERROR(UnlockIfAlarmed());
  opened_ = true;
  return Status::Ok();
}

Status GrblTurntable::Enable(bool on) {
  if (!on || !halted_) return Status::Ok();
  std::lock_guard<std::mutex> lock(move_mu_);
  halted_ = false;
  ER_RETURN_IF_ERROR(ResetAndBanner(false));
  return UnlockIfAlarmed();
}

void GrblTurntable::Halt() {
  halted_ = true;
  // Feed hold decelerates without losing position; the reset then empties the planner.
  (void)Realtime(grbl::kFeedHold);
  (void)Realtime(grbl::kSoftReset);
}

Status GrblTurntable::Home() {
  if (!config_.homing) return {Code::kUnsupported, "homing is off in $.turntable.homing"};
  std::lock_guard<std::mutex> lock(move_mu_);
  Status s = HomeLocked();
  if (!s.ok() && halted_) return {Code::kAborted, "turntable halted"};
  return s;
}

Status GrblTurntable::HomeLocked() {
  if (halted_) return {Code::kAborted, "turntable halted"};
  Drain();
  ER_RETURN_IF_ERROR(Send("$H"));
  // The ok comes when the cycle ends; status polls meanwhile tell a dead board from a slow one.
  const Nanos deadline = LinkNow() + Ms(config_.timeout_ms);
  Nanos last_poll = 0;
  int unanswered = 0;
  for (;;) {
    if (halted_) return {Code::kAborted, "turntable halted"};
    const Nanos now = LinkNow();
    if (now > deadline) return {Code::kFault, "homing did not finish in " + Fixed(config_.timeout_ms, 0) + " ms"};
    if (now - last_poll >= Ms(options_.reply_timeout_ms)) {
      if (unanswered > options_.retries)
        return {Code::kFault, "GRBL board on " + port_->Name() + " stopped answering while homing"};
      ER_RETURN_IF_ERROR(Realtime(grbl::kStatusQuery));
      last_poll = now;
      ++unanswered;
    }
    Line l;
    Status s = Next(Ms(options_.poll_ms), l);
    if (s.code() == Code::kTimeout) continue;
    ER_RETURN_IF_ERROR(s);
    if (l.kind == LineKind::kAlarm) return AlarmFault(l.code).Prefixed("homing");
    if (l.kind == LineKind::kError)
      return {Code::kFault, "$H refused: error:" + std::to_string(l.code) + " (" + grbl::ErrorMeaning(l.code) + ")"};
    if (l.kind == LineKind::kStatus) unanswered = 0;
    if (l.kind == LineKind::kOk) break;
  }
  grbl::StatusReport st;
  ER_RETURN_IF_ERROR(Query(st));
  if (st.state == "Alarm") return AlarmFault(alarm_).Prefixed("homing");
  // Table 0 is home: whatever work position the board reports after the cycle.
  home_units_ = AxisPos(st);
  position_units_ = 0.0;
  move_done_ = false;
  return Status::Ok();
}

Status GrblTurntable::SendMotion(const std::string& cmd, double target) {
  for (int attempt = 0;; ++attempt) {
    if (halted_) return {Code::kAborted, "turntable halted"};
    if (attempt > 0) {
      std::lock_guard<std::mutex> lock(stats_mu_);
      ++stats_.resends;
    }
    Reply r;
    Status s = Exchange(cmd, Ms(options_.reply_timeout_ms), r);
    if (s.ok() && r.ok) return Status::Ok();
    if (s.ok()) {  // error:N
      if (!grbl::IsTransmissionError(r.error) || attempt >= options_.retries)
        return {Code::kFault, "GRBL refused \"" + cmd + "\": error:" + std::to_string(r.error) +
                                  " (" + grbl::ErrorMeaning(r.error) + ")"};
      ER_RETURN_IF_ERROR(Send(""));
      Drain();
      continue;
    }
    if (s.code() != Code::kTimeout) return s;
    // No ok: the command or its ok was lost. Where the table is decides.
    grbl::StatusReport st;
    ER_RETURN_IF_ERROR(Query(st));
    if (st.state == "Alarm") return AlarmFault(alarm_);
    if (st.state == "Run" || st.state == "Hold" || AtTarget(TablePos(st), target))
      return Status::Ok();
    if (attempt >= options_.retries)
      return {Code::kFault, "GRBL on " + port_->Name() + " never acknowledged \"" + cmd + "\" (" +
                                std::to_string(attempt + 1) + " tries)"};
    ER_RETURN_IF_ERROR(Send(""));  // ends a line the board may hold half-received
    Drain();
  }
}

Status GrblTurntable::StopRunaway(const std::string& why) {
  Log("grbl")->warn("{}: {}; holding, resetting and sending the move again", port_->Name(), why);
  {
    std::lock_guard<std::mutex> lock(stats_mu_);
    ++stats_.runaways;
  }
  // Feed hold first: a reset once the hold is complete (Hold:0) keeps the position, a reset in
  // motion would not (ALARM:3).
  ER_RETURN_IF_ERROR(Realtime(grbl::kFeedHold));
  const Nanos deadline = LinkNow() + Ms(options_.reply_timeout_ms) * (options_.retries + 1);
  for (;;) {
    grbl::StatusReport st;
    ER_RETURN_IF_ERROR(Query(st));
    if ((st.state == "Hold" && st.substate == 0) || st.state == "Idle") break;
    if (st.state == "Alarm") return AlarmFault(alarm_);
    if (LinkNow() > deadline) return {Code::kFault, why + ", and the feed hold did not complete"};
    ER_RETURN_IF_ERROR(Realtime(grbl::kFeedHold));
  }
  ER_RETURN_IF_ERROR(ResetAndBanner(false));
  return UnlockIfAlarmed();
}

Status GrblTurntable::WaitMotion(double from, double target, bool& at_target) {
  at_target = false;
  ER_RETURN_IF_ERROR(Send("G4 P0.01"));
  const Nanos start = LinkNow();
  const Nanos deadline = start + Ms(config_.timeout_ms);
  const Nanos reply = Ms(options_.reply_timeout_ms);
  const Nanos silence = reply * (options_.retries + 1);
  // A move whose command was damaged into another valid one (a dropped '.' multiplies the
  // target, a dropped digit of F slows it) shows as travel outside [from, target] or as a move
  // far slower than the trapezoid predicts. Both are stopped and sent again.
  const double upd = config_.units_per_degree;
  const double margin = std::max(1.0 * upd, 0.01 * std::abs(target - from));
  const double lo = std::min(from, target) - margin, hi = std::max(from, target) + margin;
  const double v = config_.max_speed_dps * upd, acc = config_.accel_dps2 * upd;
  const Nanos expected = static_cast<Nanos>((std::abs(target - from) / v + v / acc) * 1e9);
  const Nanos stall = 3 * expected + silence;
  last_rx_ns_ = start;
  bool barrier = false;
  int idle_here = 0, idle_off = 0, outside = 0, barrier_resends = 0;
  double last_idle_pos = NAN;
  Nanos last_poll = 0, idle_since = 0;
  for (;;) {
    if (halted_) return {Code::kAborted, "turntable halted"};
    const Nanos now = LinkNow();
    if (now > deadline)
      return {Code::kFault, "move did not finish in " + Fixed(config_.timeout_ms, 0) + " ms"};
    if (now - last_rx_ns_ > silence)
      return {Code::kFault, "GRBL board on " + port_->Name() + " stopped answering (silent for " +
                                Fixed(ToMs(now - last_rx_ns_), 0) + " ms while moving)"};
    if (now - start > stall && idle_here == 0) {
      ER_RETURN_IF_ERROR(StopRunaway("move far slower than expected (damaged feed rate?)"));
      return Status::Ok();
    }
    if (now - last_poll >= Ms(options_.poll_ms)) {
      ER_RETURN_IF_ERROR(Realtime(grbl::kStatusQuery));
      last_poll = now;
    }
    Line l;
    Status s = Next(Ms(options_.poll_ms), l);
    if (s.code() == Code::kTimeout) continue;
    ER_RETURN_IF_ERROR(s);
    switch (l.kind) {
      case LineKind::kOk:
        barrier = true;
        break;
      case LineKind::kAlarm:
        return AlarmFault(l.code);
      case LineKind::kError:
        if (!grbl::IsTransmissionError(l.code))
          return {Code::kFault, "GRBL refused the barrier: error:" + std::to_string(l.code) +
                                    " (" + grbl::ErrorMeaning(l.code) + ")"};
        ER_RETURN_IF_ERROR(Send("G4 P0.01"));  // a dwell is harmless to repeat
        break;
      case LineKind::kStatus: {
        const grbl::StatusReport& st = l.status;
        if (st.state == "Alarm") return AlarmFault(alarm_);
        const double pos = TablePos(st);
        outside = (pos < lo || pos > hi) ? outside + 1 : 0;
        if (outside >= 2) {
          ER_RETURN_IF_ERROR(StopRunaway("table heading to " + Fixed(pos / upd, 3) +
                                         " deg, outside the commanded move"));
          return Status::Ok();
        }
        if (st.state != "Idle") {
          idle_here = idle_off = 0;
          idle_since = 0;
          break;
        }
        // Two agreeing reports: one damaged digit on the wire cannot fake a position.
        const bool agree = std::abs(pos - last_idle_pos) < 1e-6;
        last_idle_pos = pos;
        if (AtTarget(pos, target)) {
          idle_here = agree ? idle_here + 1 : 1;
          idle_off = 0;
        } else {
          idle_off = agree ? idle_off + 1 : 1;
          idle_here = 0;
        }
        if (idle_here + idle_off == 1) idle_since = now;
        if (barrier && (idle_here >= 2 || idle_off >= 2)) {
          position_units_ = pos;
          at_target = idle_here >= 2;
          return Status::Ok();
        }
        // Idle but no barrier ok: it was lost, or the dwell itself was damaged into a long one
        // (a lost '.' makes "G4 P001", a 1 s dwell that holds every line behind it). Another
        // dwell is harmless; its ok comes once the board is through. The wait doubles with each
        // resend, so a damaged dwell of seconds is ridden out within the bounded retries.
        const Nanos wait_for = reply * (Nanos{1} << std::min(barrier_resends, 6));
        if (!barrier && idle_since != 0 && now - idle_since > wait_for) {
          if (barrier_resends++ >= options_.retries)
            return {Code::kFault, "GRBL on " + port_->Name() + " never acknowledged the G4 barrier"};
          {
            std::lock_guard<std::mutex> lock(stats_mu_);
            ++stats_.resends;
          }
          ER_RETURN_IF_ERROR(Send(""));
          ER_RETURN_IF_ERROR(Send("G4 P0.01"));
          idle_since = now;
        }
        break;
      }
      default:
        break;
    }
  }
}

Status GrblTurntable::MoveTo(double angle_deg) {
  std::lock_guard<std::mutex> lock(move_mu_);
  Status s = MoveToLocked(angle_deg);
  if (!s.ok() && halted_) return {Code::kAborted, "turntable halted"};
  if (s.code() == Code::kFault && alarm_ != 0) {
    // The board still answers in alarm: learn where the table stopped, for the report.
    grbl::StatusReport st;
    if (Query(st).ok()) position_units_ = TablePos(st);
    return {s.code(), s.message() + "; table stopped at " + Fixed(MeasuredAngle(), 3) + " deg"};
  }
  return s;
}

Status GrblTurntable::MoveToLocked(double angle_deg) {
  if (halted_) return {Code::kAborted, "turntable halted"};
  if (!opened_) return {Code::kInvalidArgument, "GRBL turntable used before Open()"};
  if (alarm_ != 0) return AlarmFault(alarm_);
  move_done_ = false;
  const double target = angle_deg * config_.units_per_degree;
  const double feed = config_.max_speed_dps * config_.units_per_degree * 60.0;
  // G90 G1 in the board's work coordinates, where table 0 sits at home_units_.
  const double work_target = target + home_units_;
  const std::string cmd = "G90 G1 " + config_.axis + Fixed(work_target, 4) + " F" + Fixed(feed, 3);
  Drain();
  for (int issue = 0;; ++issue) {
    const double from = position_units_.load();
    ER_RETURN_IF_ERROR(SendMotion(cmd, target));
    bool at_target = false;
    ER_RETURN_IF_ERROR(WaitMotion(from, target, at_target));
    if (at_target) break;
    // Stopped elsewhere: a command damaged on the wire into another valid one. Absolute
    // coordinates make sending it again safe.
    if (issue >= options_.retries)
      return {Code::kFault, "table stopped at " + Fixed(MeasuredAngle(), 3) + " deg instead of " +
                                Fixed(angle_deg, 3) + " deg after " + std::to_string(issue + 1) +
                                " tries"};
    std::lock_guard<std::mutex> slock(stats_mu_);
    ++stats_.reissued_moves;
  }
  target_units_ = target;
  idle_ns_ = clock_.Now();
  move_done_ = true;
  return Status::Ok();
}

Status GrblTurntable::WaitSettled(Nanos& settled_ns) {
  std::lock_guard<std::mutex> lock(move_mu_);
  if (halted_) return {Code::kAborted, "turntable halted"};
  if (!move_done_) return {Code::kInvalidArgument, "no finished move to settle"};
  clock_.SleepUntil(idle_ns_ + Ms(config_.settle_ms));
  grbl::StatusReport st;
  Status s = QueryConfirmed(st);
  if (!s.ok()) return halted_ ? Status(Code::kAborted, "turntable halted") : s;
  if (st.state == "Alarm") return AlarmFault(alarm_);
  if (st.state != "Idle" || !AtTarget(TablePos(st), target_units_))
    return {Code::kFault, "table moved while settling (state " + st.state + ", at " +
                              Fixed(TablePos(st) / config_.units_per_degree, 3) + " deg)"};
  settled_ns = clock_.Now();
  return Status::Ok();
}

}  // namespace er::hal
