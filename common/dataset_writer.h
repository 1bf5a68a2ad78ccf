#pragma once
// Stores the messages of one or more capture sessions under a root folder, as `etex receive`
// gets them (protocol: docs in notes/protocol.md, layout in common/dataset.h):
//   session start -> <root>/<session>/capture.json, rig-config.json, calibration.json
//   frame         -> colour|range|calibration/<seq>.png|ply written atomically, THEN its tag
//                    appended to tags.jsonl (fsync'd)
//   attachment    -> <root>/<session>/<name>, recorded in capture.json
//   session end   -> ground_truth/poses.json, table_angles.json, range_poses.json (when the
//                    truth attachments are there), then capture.json with the end record
// When Store returns ok the message is durably on disk and may be acknowledged. A seq that is
// already stored with the same content is a duplicate (ack it again); with different content it
// is an error and nothing is overwritten. A folder left by an earlier receiver is resumed: its
// seqs are read back from tags.jsonl and capture.json, so a restarted receiver dedupes.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"
#include "common/wire.h"

namespace er {

struct DatasetWriterOptions {
  // capture.json's per-pass counts are rewritten at most this often while frames arrive (each
  // rewrite costs two fsyncs; tags.jsonl is the authority for counts anyway). 0: every frame.
  double capture_refresh_s = 1.0;

  Status Check() const;
};

struct StoreOutcome {
  bool duplicate = false;      // already stored before: nothing written, ack it again
  bool session_ended = false;  // the message was the session end (new or duplicate)
  std::string session_id;
  std::string session_dir;     // <root>/<session_id>
  MessageType type = MessageType::kFrame;
  std::size_t bytes_written = 0;
};

// Session ids become folder names: letters, digits, '-', '_', '.', not starting with '.'.
bool IsSafeSessionId(const std::string& id);

class DatasetWriter {
 public:
  explicit DatasetWriter(std::string root, DatasetWriterOptions options = {});
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  Status Store(const Message& m, StoreOutcome* outcome = nullptr);
  // Rewrites every capture.json whose counts are behind (the receiver calls it when idle).
  Status Flush();
  std::string SessionDir(const std::string& session_id) const;

 private:
  struct Session;
  Status GetSession(const std::string& id, Session*& out);
  Status StoreStart(Session& s, const Message& m, std::uint64_t seq, StoreOutcome& o);
  Status StoreFrame(Session& s, const Message& m, std::uint64_t seq, StoreOutcome& o);
  Status StoreAttachment(Session& s, const Message& m, std::uint64_t seq, StoreOutcome& o);
  Status StoreEnd(Session& s, const Message& m, std::uint64_t seq, StoreOutcome& o);
  Status WriteCapture(Session& s);

  std::string root_;
  DatasetWriterOptions options_;
  std::map<std::string, std::unique_ptr<Session>> sessions_;
};

}  // namespace er
