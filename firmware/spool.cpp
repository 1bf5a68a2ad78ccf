#include "firmware/spool.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/log.h"

namespace er {
namespace fs = std::filesystem;
namespace {

auto& L() {
  static auto log = Log("spool");
  return log;
}

std::int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t MtimeNs(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  return static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
}

// "000000000042.msg" -> 42; false for anything else.
bool ParseFileName(const std::string& name, std::uint64_t& seq) {
  if (name.size() != 16 || name.compare(12, 4, ".msg") != 0) return false;
  std::uint64_t v = 0;
  for (int i = 0; i < 12; ++i) {
    if (name[i] < '0' || name[i] > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(name[i] - '0');
  }
  seq = v;
  return true;
}

bool IsTempName(const std::string& name) { return name.find(".tmp.") != std::string::npos; }

// The 32 header bytes of a spool file, checked; the full check is Read's.
WireError ReadHeader(const std::string& path, const WireLimits& limits, WireHeader& h) {
  std::uint8_t buf[kWireHeaderSize];
  std::ifstream in(path, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(buf), sizeof buf)) return WireError::kTruncated;
  return ParseHeader(buf, limits, h);
}

// Straight into the caller's buffer: frames are megabytes and the uplink reads every one.
Status ReadBytes(const std::string& path, std::vector<std::uint8_t>& out) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {Code::kNotFound, path + ": " + std::strerror(errno)};
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    return {Code::kIo, path + ": fstat: " + std::strerror(errno)};
  }
  out.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  out.resize(got);  // a short read shows up as truncation in Decode
  return Status::Ok();
}

}  // namespace

Status SpoolOptions::Check() const {
  if (dir.empty()) return {Code::kInvalidArgument, "spool: dir is empty"};
  return Status::Ok();
}

std::string Spool::FileName(std::uint64_t seq) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%012llu.msg", static_cast<unsigned long long>(seq));
  return buf;
}

bool Spool::IsSafeSessionId(const std::string& id) {
  if (id.empty() || id.size() > 128 || id[0] == '.' || id == "corrupt") return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
           c == '-' || c == '_' || c == '.';
  });
}

Status Spool::Open(const SpoolOptions& options, std::unique_ptr<Spool>& out) {
  ER_RETURN_IF_ERROR(options.Check());
  std::unique_ptr<Spool> spool(new Spool(options));
  ER_RETURN_IF_ERROR(MakeDirs(options.dir).Prefixed("spool"));
  ER_RETURN_IF_ERROR(spool->Index());
  out = std::move(spool);
  return Status::Ok();
}

Status Spool::Index() {
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  fs::directory_iterator it(options_.dir, ec);
  if (ec) return {Code::kIo, "spool " + options_.dir + ": " + ec.message()};
  std::vector<std::string> session_dirs;
  for (const auto& e : it) {
    const std::string name = e.path().filename().string();
    if (e.is_directory(ec)) {
      if (name == "corrupt") continue;
      if (!IsSafeSessionId(name)) {
        L()->warn("{}: not a session folder, left alone", e.path().string());
        continue;
      }
      session_dirs.push_back(name);
    } else if (IsTempName(name)) {
      fs::remove(e.path(), ec);
      L()->info("removed leftover of an interrupted write: {}", e.path().string());
    }
  }
  std::size_t total = 0;
  for (const std::string& sid : session_dirs) {
    const std::string sdir = options_.dir + "/" + sid;
    Session session;
    std::int64_t oldest = 0;
    std::vector<std::pair<std::uint64_t, std::string>> bad;
    for (const auto& e : fs::directory_iterator(sdir, ec)) {
      const std::string name = e.path().filename().string();
      const std::string path = e.path().string();
      std::uint64_t seq = 0;
      if (IsTempName(name)) {
        fs::remove(e.path(), ec);
        L()->info("removed leftover of an interrupted write: {}", path);
        continue;
      }
      if (!ParseFileName(name, seq)) {
        L()->warn("{}: not a spool file, left alone", path);
        continue;
      }
      WireHeader h;
      WireError we = ReadHeader(path, options_.limits, h);
      SpoolEntry entry{sid, seq, h.type, path};
      session.entries[seq] = entry;
      if (we != WireError::kNone) {
        bad.emplace_back(seq, WireErrorName(we));
        continue;
      }
      const std::int64_t m = MtimeNs(path);
      if (oldest == 0 || (m != 0 && m < oldest)) oldest = m;
    }
    session.order_ns = oldest;
    // Sessions of this run come after everything found now, even if the wall clock went back
    // (a board without an RTC boots in the past).
    next_order_ns_ = std::max(next_order_ns_, oldest);
    sessions_[sid] = std::move(session);
    for (auto& [seq, why] : bad) QuarantineLocked(sid, seq, why);
    if (sessions_.count(sid) && sessions_[sid].entries.empty()) {
      // Either every message was acknowledged (the end's ack came before the crash) or the
      // session's run died with it: no message will be added to it again.
      sessions_.erase(sid);
      fs::remove(sdir, ec);
      continue;
    }
    if (sessions_.count(sid)) total += sessions_[sid].entries.size();
  }
  if (total > 0)
    L()->info("spool {}: {} message(s) in {} session(s) left to send", options_.dir, total,
              sessions_.size());
  return Status::Ok();
}

Status Spool::Put(const std::string& session_id, std::uint64_t seq, MessageType type,
                  std::span<const std::uint8_t> prefix, std::span<const std::uint8_t> payload) {
  if (!IsSafeSessionId(session_id))
    return {Code::kInvalidArgument, "spool: unsafe session id '" + session_id + "'"};
  const std::string sdir = options_.dir + "/" + session_id;
  const std::string path = sdir + "/" + FileName(seq);
  const std::uint64_t bytes = prefix.size() + payload.size();
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto sit = sessions_.find(session_id);
    if (sit != sessions_.end() && sit->second.entries.count(seq))
      return {Code::kInvalidArgument, "spool: " + path + " is already spooled"};
  }
  ER_RETURN_IF_ERROR(MakeDirs(sdir).Prefixed("spool"));
  struct statvfs vfs {};
  if (::statvfs(sdir.c_str(), &vfs) != 0)
    return {Code::kIo, "spool: statvfs " + sdir + ": " + std::strerror(errno)};
  const std::uint64_t avail = static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize;
  if (avail < bytes || avail - bytes < options_.min_free_bytes)
    return {Code::kIo, "spool " + options_.dir + ": disk full: " + std::to_string(bytes) +
                           " bytes to write, " + std::to_string(avail) + " free, " +
                           std::to_string(options_.min_free_bytes) + " must stay free"};
  ER_RETURN_IF_ERROR(WriteFileAtomic(path, prefix, payload).Prefixed("spool"));
  std::lock_guard<std::mutex> lock(mu_);
  auto [sit, created] = sessions_.try_emplace(session_id);
  if (created) {
    next_order_ns_ = std::max(WallNs(), next_order_ns_ + 1);
    sit->second.order_ns = next_order_ns_;
  }
  sit->second.entries[seq] = SpoolEntry{session_id, seq, type, path};
  return Status::Ok();
}

std::vector<SpoolEntry> Spool::Pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<const std::pair<const std::string, Session>*> order;
  for (const auto& kv : sessions_) order.push_back(&kv);
  std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) {
    if (a->second.order_ns != b->second.order_ns) return a->second.order_ns < b->second.order_ns;
    return a->first < b->first;
  });
  std::vector<SpoolEntry> out;
  for (auto* kv : order)
    for (const auto& [seq, e] : kv->second.entries) out.push_back(e);
  return out;
}

std::size_t Spool::PendingCount() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t n = 0;
  for (const auto& [sid, s] : sessions_) n += s.entries.size();
  return n;
}

Status Spool::Read(const SpoolEntry& entry, std::vector<std::uint8_t>& bytes, Message* message) {
  Status s = ReadBytes(entry.path, bytes);
  if (!s.ok()) {
    std::lock_guard<std::mutex> lock(mu_);
    auto sit = sessions_.find(entry.session_id);
    if (sit == sessions_.end() || !sit->second.entries.count(entry.seq))
      return {Code::kNotFound, "spool: " + entry.path + " is no longer spooled"};
    return s.Prefixed("spool");
  }
  Message m;
  WireError we = Decode(bytes, options_.limits, m);
  std::string why;
  if (we != WireError::kNone) {
    why = WireErrorName(we);
  } else if (m.session_id() != entry.session_id || m.seq() != entry.seq) {
    why = "tag names " + m.session_id() + "/" + std::to_string(m.seq());
  }
  if (!why.empty()) {
    std::lock_guard<std::mutex> lock(mu_);
    QuarantineLocked(entry.session_id, entry.seq, why);
    bytes.clear();
    return {Code::kDataLoss, "spool: " + entry.path + ": " + why + " (moved to corrupt/)"};
  }
  if (message) *message = std::move(m);
  return Status::Ok();
}

Status Spool::Ack(const std::string& session_id, std::uint64_t seq) {
  std::lock_guard<std::mutex> lock(mu_);
  auto sit = sessions_.find(session_id);
  if (sit == sessions_.end()) return {Code::kNotFound, "spool: no session " + session_id};
  auto eit = sit->second.entries.find(seq);
  if (eit == sit->second.entries.end())
    return {Code::kNotFound, "spool: " + session_id + "/" + FileName(seq) + " not spooled"};
  if (::unlink(eit->second.path.c_str()) != 0 && errno != ENOENT)
    return {Code::kIo, "spool: unlink " + eit->second.path + ": " + std::strerror(errno)};
  if (eit->second.type == MessageType::kSessionEnd) sit->second.end_acked = true;
  sit->second.entries.erase(eit);
  DropSessionIfDoneLocked(session_id);
  return Status::Ok();
}

void Spool::DropSessionIfDoneLocked(const std::string& session_id) {
  auto sit = sessions_.find(session_id);
  if (sit == sessions_.end() || !sit->second.end_acked || !sit->second.entries.empty()) return;
  sessions_.erase(sit);
  std::error_code ec;
  fs::remove(options_.dir + "/" + session_id, ec);
  if (ec) L()->warn("spool: cannot remove {}/{}: {}", options_.dir, session_id, ec.message());
}

void Spool::QuarantineLocked(const std::string& session_id, std::uint64_t seq,
                             const std::string& why) {
  auto sit = sessions_.find(session_id);
  if (sit == sessions_.end()) return;
  auto eit = sit->second.entries.find(seq);
  if (eit == sit->second.entries.end()) return;
  const std::string from = eit->second.path;
  std::error_code ec;
  fs::create_directories(CorruptDir(), ec);
  std::string to = CorruptDir() + "/" + session_id + "_" + FileName(seq);
  for (int i = 1; fs::exists(to, ec); ++i)
    to = CorruptDir() + "/" + session_id + "_" + FileName(seq) + "." + std::to_string(i);
  fs::rename(from, to, ec);
  if (ec)
    L()->error("corrupt spool file {} ({}) could not be moved to {}: {}; it will not be sent",
               from, why, to, ec.message());
  else
    L()->error("corrupt spool file {} ({}): moved to {}", from, why, to);
  sit->second.entries.erase(eit);
}

}  // namespace er
