#include "hal/sim/grbl_sim.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <random>

namespace er::hal::sim {
namespace {

using SteadyClock = std::chrono::steady_clock;

double Seconds(SteadyClock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

Status Errno(const std::string& what) {
  return {Code::kIo, what + ": " + std::strerror(errno)};
}

}  // namespace

Status GrblSimOptions::Check() const {
  if (axis < 0 || axis > 5) return {Code::kInvalidArgument, "grbl sim: axis must be 0..5"};
  if (!(steps_per_unit > 0) || !(max_rate > 0))
    return {Code::kInvalidArgument, "grbl sim: steps_per_unit and max_rate must be > 0"};
  if (drop_probability < 0 || drop_probability >= 1 || garble_probability < 0 ||
      garble_probability > 1)
    return {Code::kInvalidArgument, "grbl sim: probabilities must lie in [0, 1)"};
  return Status::Ok();
}

bool IsGrblSimSpec(const std::string& port) { return port.rfind("sim:grbl", 0) == 0; }

Status ParseGrblSimSpec(const std::string& spec, GrblSimOptions& out) {
  if (!IsGrblSimSpec(spec))
    return {Code::kInvalidArgument, "\"" + spec + "\" is not a sim:grbl port"};
  std::string rest = spec.substr(8);
  if (rest.empty()) return out.Check();
  if (rest[0] != '?') return {Code::kInvalidArgument, "sim:grbl options start with '?'"};
  rest.erase(0, 1);
  std::size_t pos = 0;
  while (pos <= rest.size()) {
    std::size_t amp = rest.find('&', pos);
    if (amp == std::string::npos) amp = rest.size();
    const std::string kv = rest.substr(pos, amp - pos);
    pos = amp + 1;
    if (kv.empty()) continue;
    const std::size_t eq = kv.find('=');
    const std::string key = kv.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0')
      return {Code::kInvalidArgument, "sim:grbl option " + key + " needs a number"};
    if (key == "drop") out.drop_probability = v;
    else if (key == "garble") out.garble_probability = v;
    else if (key == "silent_after") out.silent_after_lines = static_cast<int>(v);
    else if (key == "silent_after_moves") out.silent_after_moves = static_cast<int>(v);
    else if (key == "alarm_after") out.alarm_after_moves = static_cast<int>(v);
    else if (key == "alarm") out.alarm_code = static_cast<int>(v);
    else if (key == "homing") out.homing_enabled = v != 0;
    else if (key == "seed") out.seed = static_cast<std::uint64_t>(v);
    else if (key == "steps") out.steps_per_unit = v;
    else if (key == "rate") out.max_rate = v;
    else return {Code::kInvalidArgument, "sim:grbl has no option " + key};
  }
  return out.Check();
}

// Everything the board thread owns. Other threads read through `mu`.
struct GrblSim::Impl {
  GrblSimOptions opt;
  int master = -1;
  int slave = -1;  // held open so the master never sees a hang-up between client opens
  std::mt19937_64 rng;

  enum class State { kIdle, kRun, kHold, kAlarm, kHome };
  struct Block {
    bool dwell = false;
    double target = 0;   // machine units
    double speed = 0;    // units/s
    double seconds = 0;  // dwell
  };

  mutable std::mutex mu;
  State state = State::kIdle;
  double pos = 0;  // machine position of the axis
  // The block in progress.
  std::deque<Block> planner;
  bool block_active = false;
  double block_t0 = 0, block_p0 = 0;
  bool alarm_in_block = false;
  double hold_pos = 0;
  double home_done_at = 0;
  bool homing_ok_pending = false;
  // Line protocol.
  std::string rx;
  std::deque<std::string> lines;  // received, not yet executed (held back by a dwell)
  bool dwell_blocking = false;    // a G4's ok is owed: later lines wait
  // Modal state.
  bool rapid = true;
  bool absolute = true;
  double feed = 0;
  int reports = 0;
  Counters counters;
  std::map<int, double> settings;

  double Now() const { return Seconds(SteadyClock::now()); }
  bool Chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0, 1)(rng) < p; }

  void InitSettings() {
    settings = {{0, 10},  {1, 25},  {2, 0},   {3, 0},   {4, 0},   {5, 0},  {6, 0},
                {10, 1},  {11, 0.010}, {12, 0.002}, {13, 0}, {20, 0}, {21, 0},
                {22, opt.homing_enabled ? 1.0 : 0.0}, {23, 0}, {24, 25}, {25, 500},
                {26, 250}, {27, 1}, {30, 1000}, {31, 0}, {32, 0}};
    for (int i = 0; i < 3; ++i) {
      settings[100 + i] = i == opt.axis ? opt.steps_per_unit : 250;
      settings[110 + i] = i == opt.axis ? opt.max_rate : 500;
      settings[120 + i] = i == opt.axis ? opt.accel : 10;
      settings[130 + i] = 200;
    }
  }

  // Sends one line (+CRLF) through the faulty wire.
  void Emit(std::string line) {
    if (counters.silent) return;
    if (Chance(opt.garble_probability) && !line.empty()) {
      const int n = 1 + static_cast<int>(rng() % 3);
      for (int i = 0; i < n; ++i)
        line[rng() % line.size()] = static_cast<char>(0x21 + rng() % 94);
      ++counters.lines_garbled;
    }
    line += "\r\n";
    std::string wire;
    for (char c : line) {
      if (Chance(opt.drop_probability)) {
        ++counters.bytes_dropped;
        continue;
      }
      wire += c;
    }
    // Non-blocking: a full pty buffer loses bytes, as a UART overrun would.
    if (!wire.empty()) (void)!write(master, wire.data(), wire.size());
  }

  // "x,y,z" with our axis at `value`, the others at 0.
  std::string Join(int n, double value) const {
    std::string r;
    for (int i = 0; i < n; ++i) {
      if (i) r += ',';
      r += Fmt(i == opt.axis ? value : 0.0);
    }
    return r;
  }

  double CurrentPos(double now) const {
    if (!block_active || state == State::kHold) return state == State::kHold ? hold_pos : pos;
    const Block& b = planner.front();
    if (b.dwell) return pos;
    const double dist = b.target - block_p0;
    const double travelled = std::min(std::abs(dist), b.speed * (now - block_t0));
    return block_p0 + (dist < 0 ? -travelled : travelled);
  }

  void StatusReport() {
    const double now = Now();
    const double p = CurrentPos(now);
    const char* name = "Idle";
    switch (state) {
      case State::kIdle: name = "Idle"; break;
      case State::kRun: name = "Run"; break;
      case State::kHold: name = "Hold:0"; break;
      case State::kAlarm: name = "Alarm"; break;
      case State::kHome: name = "Home"; break;
    }
    const int n = std::max(3, opt.axis + 1);
    std::string s = std::string("<") + name + "|MPos:";
    s += Join(n, p);
    const double speed = (state == State::kRun && block_active && !planner.front().dwell)
                             ? planner.front().speed * 60 : 0;
    s += "|FS:" + std::to_string(static_cast<int>(speed)) + ",0";
    if (reports++ % 10 == 0) {
      s += "|WCO:" + Join(n, opt.g54);
    }
    Emit(s + ">");
  }

  void Banner() {
    Emit("");
    Emit("Grbl " + opt.version + " ['$' for help]");
    if (state == State::kAlarm) Emit("[MSG:'$H'|'$X' to unlock]");
  }

  void RaiseAlarm(int code, const char* msg) {
    pos = CurrentPos(Now());
    planner.clear();
    block_active = false;
    lines.clear();
    dwell_blocking = false;
    homing_ok_pending = false;
    state = State::kAlarm;
    counters.alarmed = true;
    Emit("ALARM:" + std::to_string(code));
    if (msg) Emit(msg);
  }

  void SoftReset() {
    ++counters.resets;
    // A completed feed hold (Hold:0) is safe to reset from, as in GRBL; motion is not.
    const bool moving = state == State::kRun || state == State::kHome;
    pos = CurrentPos(Now());
    planner.clear();
    block_active = false;
    lines.clear();
    rx.clear();
    dwell_blocking = false;
    homing_ok_pending = false;
    rapid = true;
    absolute = true;
    if (moving) {
      state = State::kAlarm;
      counters.alarmed = true;
      Emit("ALARM:3");
    } else if (state != State::kAlarm) {
      state = State::kIdle;
    }
    Banner();
  }

  void Realtime(char c) {
    if (c == '?') {
      StatusReport();
    } else if (c == '!') {
      if (state == State::kRun) {
        hold_pos = CurrentPos(Now());
        state = State::kHold;
      }
    } else if (c == '~') {
      if (state == State::kHold) {
        pos = hold_pos;
        block_p0 = hold_pos;
        block_t0 = Now();
        state = State::kRun;
      }
    } else if (c == 0x18) {
      SoftReset();
    }
  }

  void Byte(char c) {
    if (c == '?' || c == '!' || c == '~' || c == 0x18) return Realtime(c);
    if (c == '\n' || c == '\r') {
      lines.push_back(rx);
      rx.clear();
      ++counters.lines_received;
      if (opt.silent_after_lines >= 0 && counters.lines_received >= opt.silent_after_lines)
        counters.silent = true;
      return;
    }
    if (rx.size() < 256) rx += c;
  }

  // GRBL strips spaces, upper-cases and drops comments before parsing.
  static std::string Normalise(const std::string& raw) {
    std::string s;
    int paren = 0;
    for (char c : raw) {
      if (c == '(') ++paren;
      else if (c == ')') paren = std::max(0, paren - 1);
      else if (c == ';') break;
      else if (!paren && !std::isspace(static_cast<unsigned char>(c)))
        s += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    return s;
  }

  void Setting(const std::string& s) {
    const std::size_t eq = s.find('=');
    char* end = nullptr;
    const long key = std::strtol(s.c_str() + 1, &end, 10);
    if (end != s.c_str() + eq || eq == 1) return Emit("error:3");
    char* vend = nullptr;
    const double v = std::strtod(s.c_str() + eq + 1, &vend);
    if (*vend != '\0' || eq + 1 == s.size()) return Emit("error:2");
    if (!settings.count(static_cast<int>(key))) return Emit("error:3");
    settings[static_cast<int>(key)] = v;
    Emit("ok");
  }

  void Dollar(const std::string& s) {
    const bool busy = state == State::kRun || state == State::kHold || state == State::kHome;
    if (s == "$") {
      Emit("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]");
      return Emit("ok");
    }
    if (busy) return Emit("error:8");
    if (s == "$$") {
      for (const auto& [k, v] : settings) {
        char buf[48];
        if (v == std::floor(v)) std::snprintf(buf, sizeof buf, "$%d=%d", k, static_cast<int>(v));
        else std::snprintf(buf, sizeof buf, "$%d=%.3f", k, v);
        Emit(buf);
      }
      return Emit("ok");
    }
    if (s == "$#") {
      const int n = std::max(3, opt.axis + 1);
      auto vec = [&](double axis_value) { return Join(n, axis_value); };
      Emit("[G54:" + vec(opt.g54) + "]");
      for (const char* g : {"G55", "G56", "G57", "G58", "G59", "G28", "G30", "G92"})
        Emit(std::string("[") + g + ":" + vec(0) + "]");
      Emit("[TLO:0.000]");
      Emit("[PRB:" + vec(0) + ":0]");
      return Emit("ok");
    }
    if (s == "$I") {
      Emit("[VER:" + opt.version + ".sim:]");
      Emit("[OPT:V,15,128]");
      return Emit("ok");
    }
    if (s == "$X") {
      if (state == State::kAlarm) {
        state = State::kIdle;
        Emit("[MSG:Caution: Unlocked]");
      }
      return Emit("ok");
    }
    if (s == "$H") {
      if (settings[22] == 0) return Emit("error:5");
      state = State::kHome;
      home_done_at = Now() + opt.homing_ms / 1000.0;
      homing_ok_pending = true;
      return;
    }
    if (s.size() > 1 && std::isdigit(static_cast<unsigned char>(s[1]))) return Setting(s);
    Emit("error:3");
  }

  // Executes one G-code block; returns false when the line must wait (it queued a dwell).
  void GCode(const std::string& s) {
    if (state == State::kAlarm) return Emit("error:9");
    std::map<char, double> words;
    std::vector<int> gs;
    std::size_t i = 0;
    while (i < s.size()) {
      const char letter = s[i++];
      if (!std::isalpha(static_cast<unsigned char>(letter))) return Emit("error:1");
      const std::size_t start = i;
      if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
      std::size_t digits = 0;
      bool dot = false;
      while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || (s[i] == '.' && !dot))) {
        if (s[i] == '.') dot = true;
        else ++digits;
        ++i;
      }
      if (digits == 0) return Emit("error:2");
      const double v = std::strtod(s.substr(start, i - start).c_str(), nullptr);
      if (letter == 'G') {
        gs.push_back(static_cast<int>(std::lround(v * 10)));
      } else if (std::string("XYZABCFPNM").find(letter) != std::string::npos) {
        if (words.count(letter)) return Emit("error:25");
        words[letter] = v;
      } else {
        return Emit("error:20");
      }
    }
    bool dwell = false, machine = false;
    int motion = -1;
    bool abs_mode = absolute;
    for (int g : gs) {
      switch (g) {
        case 0: case 10:
          if (motion >= 0) return Emit("error:21");
          motion = g / 10;
          break;
        case 40: dwell = true; break;
        case 530: machine = true; break;
        case 900: abs_mode = true; break;
        case 910: abs_mode = false; break;
        case 170: case 210: case 540: case 940: break;
        default: return Emit("error:20");
      }
    }
    absolute = abs_mode;
    if (motion >= 0) rapid = motion == 0;
    if (words.count('F')) {
      if (words['F'] <= 0) return Emit("error:4");
      feed = words['F'];
    }
    const char axis = "XYZABC"[opt.axis];
    if (dwell) {
      if (!words.count('P')) return Emit("error:28");
      if (words['P'] < 0) return Emit("error:4");
      planner.push_back({true, 0, 0, words['P']});
      dwell_blocking = true;  // the ok comes when the dwell ends
      return;
    }
    if (words.count(axis)) {
      if (!rapid && feed <= 0) return Emit("error:22");
      const double last = planner.empty() || planner.back().dwell ? pos : planner.back().target;
      double target = words[axis];
      if (machine) {
      } else if (absolute) {
        target += opt.g54;
      } else {
        target += last;
      }
      const double speed = (rapid ? opt.max_rate : std::min(feed, opt.max_rate)) / 60.0;
      planner.push_back({false, target, speed, 0});
    }
    Emit("ok");
  }

  void Execute(const std::string& raw) {
    const std::string s = Normalise(raw);
    if (s.empty()) return Emit("ok");
    if (s[0] == '$') return Dollar(s);
    GCode(s);
  }

  // Advances motion, homing and dwell to `now`.
  void Step() {
    const double now = Now();
    if (state == State::kHome && now >= home_done_at) {
      pos = opt.home_position;
      state = State::kIdle;
      if (homing_ok_pending) Emit("ok");
      homing_ok_pending = false;
    }
    if (state != State::kAlarm && state != State::kHold && state != State::kHome) Advance(now);
    // A dwell holds the lines behind it, as GRBL's protocol loop does; so does homing.
    while (!dwell_blocking && !lines.empty() && state != State::kHome) {
      std::string l = lines.front();
      lines.pop_front();
      Execute(l);
    }
  }

  void Advance(double now) {
    for (;;) {
      if (!block_active) {
        if (planner.empty()) {
          state = State::kIdle;
          break;
        }
        block_active = true;
        block_t0 = now;
        block_p0 = pos;
        const Block& b = planner.front();
        alarm_in_block = !b.dwell && opt.alarm_after_moves >= 0 &&
                         counters.moves_completed == opt.alarm_after_moves;
        state = b.dwell ? State::kIdle : State::kRun;
      }
      const Block& b = planner.front();
      if (b.dwell) {
        if (now - block_t0 < b.seconds) break;
        planner.pop_front();
        block_active = false;
        dwell_blocking = false;
        Emit("ok");
        continue;
      }
      const double duration = std::abs(b.target - block_p0) / b.speed;
      if (alarm_in_block && now - block_t0 >= duration / 2) {
        // A limit switch halfway: the axis stops dead on it.
        const double at = (block_p0 + b.target) / 2;
        alarm_in_block = false;
        opt.alarm_after_moves = -1;
        RaiseAlarm(opt.alarm_code, opt.alarm_code == 1 ? "[MSG:Reset to continue]" : nullptr);
        pos = at;
        return;
      }
      if (now - block_t0 < duration) break;
      pos = b.target;
      planner.pop_front();
      block_active = false;
      ++counters.moves_completed;
      if (opt.silent_after_moves >= 0 && counters.moves_completed >= opt.silent_after_moves)
        counters.silent = true;
    }
  }
};

Status GrblSim::Start(const GrblSimOptions& options, std::unique_ptr<GrblSim>& out) {
  ER_RETURN_IF_ERROR(options.Check());
  std::unique_ptr<GrblSim> sim(new GrblSim());
  sim->impl_ = std::make_unique<Impl>();
  Impl& im = *sim->impl_;
  im.opt = options;
  im.rng.seed(options.seed);
  im.pos = options.start_position;
  im.state = options.homing_enabled ? Impl::State::kAlarm : Impl::State::kIdle;
  im.InitSettings();

  im.master = posix_openpt(O_RDWR | O_NOCTTY);
  if (im.master < 0) return Errno("posix_openpt");
  if (grantpt(im.master) != 0 || unlockpt(im.master) != 0) return Errno("grantpt/unlockpt");
  char name[128];
  if (ptsname_r(im.master, name, sizeof name) != 0) return Errno("ptsname");
  sim->slave_path_ = name;
  // Raw on both ends: no echo, no line editing, no CR/LF translation.
  termios t{};
  if (tcgetattr(im.master, &t) == 0) {
    cfmakeraw(&t);
    tcsetattr(im.master, TCSANOW, &t);
  }
  im.slave = open(name, O_RDWR | O_NOCTTY);
  if (im.slave < 0) return Errno(std::string("open ") + name);
  if (tcgetattr(im.slave, &t) == 0) {
    cfmakeraw(&t);
    cfsetspeed(&t, B115200);
    tcsetattr(im.slave, TCSANOW, &t);
  }
  fcntl(im.master, F_SETFL, fcntl(im.master, F_GETFL) | O_NONBLOCK);
  im.Banner();  // the power-on banner; a driver flushes it and resets
  sim->thread_ = std::thread([s = sim.get()] { s->Run(); });
  out = std::move(sim);
  return Status::Ok();
}

GrblSim::~GrblSim() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (impl_) {
    if (impl_->slave >= 0) close(impl_->slave);
    if (impl_->master >= 0) close(impl_->master);
  }
}

void GrblSim::Run() {
  Impl& im = *impl_;
  char buf[256];
  while (!stop_) {
    pollfd p{im.master, POLLIN, 0};
    const int r = poll(&p, 1, 1);
    std::lock_guard<std::mutex> lock(im.mu);
    if (r > 0 && (p.revents & POLLIN)) {
      const ssize_t n = read(im.master, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        if (im.counters.silent) break;
        if (im.Chance(im.opt.drop_probability)) {
          ++im.counters.bytes_dropped;
          continue;
        }
        im.Byte(buf[i]);
      }
    }
    if (!im.counters.silent) im.Step();
  }
}

double GrblSim::Position() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->CurrentPos(impl_->Now());
}

GrblSim::Counters GrblSim::GetCounters() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->counters;
}

void GrblSim::SetSilent(bool silent) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->counters.silent = silent;
}

}  // namespace er::hal::sim

namespace er::hal::sim {

void GrblSim::SilenceAfterLines(int more) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->opt.silent_after_lines = impl_->counters.lines_received + more;
}

}  // namespace er::hal::sim
