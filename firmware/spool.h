#pragma once
// The rig's on-disk spool (protocol.md): <dir>/<session_id>/<seq:012>.msg holds the exact wire
// bytes of every message the rig sends, written atomically before it is sent and deleted when the
// host acknowledges it. A restart resends what is left, so a dropped link or a crash loses
// nothing. Thread-safe: the sequencer puts, the uplink reads and acks.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"
#include "common/wire.h"

namespace er {

struct SpoolOptions {
  std::string dir;                            // the spool folder; created when missing
  std::uint64_t min_free_bytes = 64ull << 20; // a Put that would leave less free space fails
  WireLimits limits;                          // what Read accepts from a spool file

  Status Check() const;
};

// One spooled message, as Pending() lists it.
struct SpoolEntry {
  std::string session_id;
  std::uint64_t seq = 0;
  MessageType type = MessageType::kFrame;
  std::string path;
};

class Spool {
 public:
  // Creates the folder, removes *.tmp.* leftovers of interrupted writes and empty session
  // folders, quarantines files whose header is not a wire header, and indexes the rest.
  static Status Open(const SpoolOptions& options, std::unique_ptr<Spool>& out);

  // Writes prefix+payload atomically as <session>/<seq>.msg. Fails (and writes nothing) when the
  // disk would drop below min_free_bytes, when the entry exists, or when the id is unsafe.
  Status Put(const std::string& session_id, std::uint64_t seq, MessageType type,
             std::span<const std::uint8_t> prefix, std::span<const std::uint8_t> payload);
  // Everything not acknowledged: older sessions first, then by seq.
  std::vector<SpoolEntry> Pending() const;
  std::size_t PendingCount() const;
  // Reads and verifies one entry (wire Decode, and the tag's session_id/seq match the name).
  // A corrupt file is moved to <dir>/corrupt/, logged, dropped from Pending(), and kDataLoss
  // is returned. `message` may be null when only the bytes are wanted.
  Status Read(const SpoolEntry& entry, std::vector<std::uint8_t>& bytes, Message* message);
  // Deletes the acknowledged file; removes the session folder once it is empty and its session
  // end has been acknowledged. kNotFound when the entry is not (or no longer) spooled.
  Status Ack(const std::string& session_id, std::uint64_t seq);

  const std::string& dir() const { return options_.dir; }
  std::string CorruptDir() const { return options_.dir + "/corrupt"; }
  // 12-digit file name of a seq: "000000000042.msg".
  static std::string FileName(std::uint64_t seq);
  // Session ids become folder names: no separators, no dot files, not "corrupt".
  static bool IsSafeSessionId(const std::string& id);

 private:
  struct Session {
    std::int64_t order_ns = 0;    // mtime of its oldest file at open, or creation time
    bool end_acked = false;
    std::map<std::uint64_t, SpoolEntry> entries;
  };
  explicit Spool(SpoolOptions options) : options_(std::move(options)) {}
  Status Index();
  void QuarantineLocked(const std::string& session_id, std::uint64_t seq, const std::string& why);
  void DropSessionIfDoneLocked(const std::string& session_id);

  SpoolOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, Session> sessions_;
  std::int64_t next_order_ns_ = 0;  // keeps sessions created in this run in creation order
};

}  // namespace er
