#include "common/dataset_writer.h"

#include <cstdio>
#include <filesystem>
#include <set>

#include "common/atomic_file.h"
#include "common/crc32c.h"
#include "common/dataset.h"
#include "common/dataset_json.h"
#include "common/dataset_tags.h"
#include "common/dataset_truth.h"
#include "common/frame_tag.h"
#include "common/image_io.h"
#include "common/json_reader.h"
#include "common/log.h"

namespace er {
namespace fs = std::filesystem;
using SteadyClock = std::chrono::steady_clock;

namespace {

std::string Hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return buf;
}

std::uint32_t CrcOf(std::span<const std::uint8_t> bytes) {
  return Crc32c(0, bytes.data(), bytes.size());
}

std::int64_t UnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool GetSeq(const nlohmann::json& j, const char* key, std::uint64_t& out) {
  if (!j.is_object()) return false;
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned()) return false;
  out = it->get<std::uint64_t>();
  return true;
}

// CRC32C of a frame file as the reader computes it (decoded pixels for PNG, bytes for PLY).
Status StoredFrameCrc(const std::string& path, const FrameTag& t, std::uint32_t& crc) {
  if (t.pass == Pass::kRange) {
    std::string bytes;
    ER_RETURN_IF_ERROR(ReadFile(path, bytes));
    crc = Crc32c(0, bytes.data(), bytes.size());
    return Status::Ok();
  }
  RgbImage img;
  ER_RETURN_IF_ERROR(ReadPng(path, img));
  if (img.width != t.width || img.height != t.height) {
    crc = ~t.payload_crc32c;  // a different size is different content
    return Status::Ok();
  }
  crc = Crc32c(0, img.data.data(), img.data.size());
  return Status::Ok();
}

}  // namespace

struct DatasetWriter::Session {
  struct Known {
    MessageType type;
    std::uint32_t crc;  // CRC32C of the payload
  };
  std::string id;
  std::string dir;
  nlohmann::json capture;
  std::map<std::uint64_t, Known> known;
  std::map<std::string, int> received;
  std::set<std::string> made_dirs;
  bool capture_on_disk = false;
  bool dirty = false;
  SteadyClock::time_point last_write{};
};

Status DatasetWriterOptions::Check() const {
  if (!(capture_refresh_s >= 0))
    return {Code::kInvalidArgument, "capture_refresh_s: expected a number >= 0"};
  return Status::Ok();
}

bool IsSafeSessionId(const std::string& id) {
  if (id.empty() || id.size() > 128 || id[0] == '.') return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

DatasetWriter::DatasetWriter(std::string root, DatasetWriterOptions options)
    : root_(std::move(root)), options_(options) {}

DatasetWriter::~DatasetWriter() {
  Status s = Flush();
  if (!s.ok()) Log("dataset")->error("{}", s.ToString());
}

std::string DatasetWriter::SessionDir(const std::string& session_id) const {
  return root_ + "/" + session_id;
}

Status DatasetWriter::GetSession(const std::string& id, Session*& out) {
  if (auto it = sessions_.find(id); it != sessions_.end()) {
    out = it->second.get();
    return Status::Ok();
  }
  auto s = std::make_unique<Session>();
  s->id = id;
  s->dir = SessionDir(id);
  s->capture = {{"session_id", id}, {"status", "receiving"}};
  const std::string where = "cannot resume " + s->dir;

  const std::string cap_path = s->dir + "/" + kCaptureFile;
  if (PathExists(cap_path)) {
    nlohmann::json j;
    if (Status st = ReadJsonFile(cap_path, j); !st.ok())
      return {Code::kDataLoss, where + ": " + st.message()};
    if (!j.is_object()) return {Code::kDataLoss, where + ": capture.json is not a JSON object"};
    s->capture = std::move(j);
    s->capture_on_disk = true;
    std::uint64_t seq = 0;
    if (GetSeq(s->capture, "start_seq", seq))
      s->known[seq] = {MessageType::kSessionStart,
                       json::U32(s->capture, "start_crc32c")};
    for (const auto& a : json::Field(s->capture, "attachments"))
      if (GetSeq(a, "seq", seq))
        s->known[seq] = {MessageType::kAttachment, json::U32(a, "crc32c")};
    if (GetSeq(json::Field(s->capture, "end"), "seq", seq))
      s->known[seq] = {MessageType::kSessionEnd, CrcOf({})};
  }

  const std::string tags_path = s->dir + "/" + kTagsFile;
  TagLines lines;
  Status st = ReadTagLines(tags_path, lines);
  if (!st.ok() && st.code() != Code::kNotFound) return st.Prefixed(where);
  if (st.ok()) {
    const std::size_t damaged = lines.problems.size() - (lines.torn_tail ? 1 : 0);
    if (damaged > 0)
      return {Code::kDataLoss, where + ": " + lines.problems.front() +
                                   " (tags.jsonl is damaged inside; repair it or move the "
                                   "folder away)"};
    if (lines.torn_tail) {
      // The torn line was never acknowledged, so the rig will resend it; cut it off so the next
      // append starts on a fresh line.
      std::string text;
      ER_RETURN_IF_ERROR(ReadFile(tags_path, text));
      text.resize(lines.good_bytes);
      ER_RETURN_IF_ERROR(WriteFileAtomic(tags_path, text));
      Log("dataset")->warn("{}: cut off a torn last line of tags.jsonl ({})", s->dir,
                           lines.problems.back());
    }
    for (const TagLine& l : lines.tags)
      if (s->known.emplace(l.tag.seq, Session::Known{MessageType::kFrame, l.tag.payload_crc32c})
              .second)
        s->received[PassName(l.tag.pass)]++;
  }
  if (!s->known.empty())
    Log("dataset")->info("resuming {}: {} message(s) already stored", s->dir, s->known.size());
  out = s.get();
  sessions_[id] = std::move(s);
  return Status::Ok();
}

Status DatasetWriter::Store(const Message& m, StoreOutcome* outcome) {
  StoreOutcome o;
  o.type = m.type;
  if (m.type == MessageType::kAck)
    return {Code::kInvalidArgument, "an ack arrived from the rig; only the host sends acks"};
  const std::string id = m.session_id();
  if (!IsSafeSessionId(id))
    return {Code::kInvalidArgument, "session id \"" + id + "\" cannot be a folder name "
                                    "(letters, digits, '-', '_', '.' only)"};
  std::uint64_t seq = 0;
  if (!GetSeq(m.tag, "seq", seq))
    return {Code::kInvalidArgument, "session " + id + ": tag.seq: expected an unsigned integer"};
  Session* s = nullptr;
  ER_RETURN_IF_ERROR(GetSession(id, s));
  o.session_id = id;
  o.session_dir = s->dir;

  const std::uint32_t crc = CrcOf(m.payload);
  if (auto it = s->known.find(seq); it != s->known.end()) {
    if (it->second.type != m.type || it->second.crc != crc)
      return {Code::kDataLoss,
              "session " + id + " seq " + std::to_string(seq) + ": already stored as a " +
                  MessageTypeName(it->second.type) + " with payload CRC32C " +
                  Hex(it->second.crc) + ", this " + MessageTypeName(m.type) + " has " + Hex(crc) +
                  "; refusing to overwrite it"};
    o.duplicate = true;
    o.session_ended = m.type == MessageType::kSessionEnd;
    if (outcome) *outcome = o;
    return Status::Ok();
  }

  Status st;
  switch (m.type) {
    case MessageType::kSessionStart: st = StoreStart(*s, m, seq, o); break;
    case MessageType::kFrame: st = StoreFrame(*s, m, seq, o); break;
    case MessageType::kAttachment: st = StoreAttachment(*s, m, seq, o); break;
    case MessageType::kSessionEnd: st = StoreEnd(*s, m, seq, o); break;
    case MessageType::kAck: break;
  }
  if (!st.ok()) return st;
  s->known[seq] = {m.type, crc};
  if (outcome) *outcome = o;
  return Status::Ok();
}

Status DatasetWriter::StoreStart(Session& s, const Message& m, std::uint64_t seq,
                                 StoreOutcome& o) {
  ER_RETURN_IF_ERROR(MakeDirs(s.dir));
  if (!m.payload.empty()) {
    ER_RETURN_IF_ERROR(WriteFileAtomic(s.dir + "/" + kRigConfigFile, m.payload));
  } else {
    Log("dataset")->warn("session {}: the session start carries no rig-config", s.id);
  }
  if (m.tag.contains("calibration"))
    ER_RETURN_IF_ERROR(
        WriteFileAtomic(s.dir + "/" + kCalibrationFile, m.tag["calibration"].dump(2) + "\n"));
  for (const char* key : {"profile", "rig_name", "started_unix_ms", "passes"})
    if (m.tag.contains(key)) s.capture[key] = m.tag[key];
  s.capture["start_seq"] = seq;
  s.capture["start_crc32c"] = CrcOf(m.payload);
  o.bytes_written = m.payload.size();
  Log("dataset")->info("session {} started (profile {}) -> {}", s.id,
                       json::Str(m.tag, "profile", "?"), s.dir);
  return WriteCapture(s);
}

Status DatasetWriter::StoreFrame(Session& s, const Message& m, std::uint64_t seq,
                                 StoreOutcome& o) {
  const std::string where = "session " + s.id + " seq " + std::to_string(seq);
  FrameTag t;
  ER_RETURN_IF_ERROR(FrameTag::FromJson(m.tag, t).Prefixed(where));
  const std::uint32_t crc = CrcOf(m.payload);
  if (crc != t.payload_crc32c)
    return {Code::kDataLoss, where + ": payload CRC32C " + Hex(crc) + " differs from the tag's " +
                                 Hex(t.payload_crc32c)};
  if (t.pass == Pass::kRange) {
    if (t.pixel_format != "PLY")
      return {Code::kUnsupported,
              where + ": range frames must be \"PLY\", got \"" + t.pixel_format + "\""};
  } else {
    if (t.pixel_format != "RGB24")
      return {Code::kUnsupported,
              where + ": image frames must be \"RGB24\", got \"" + t.pixel_format + "\""};
    const std::size_t want = static_cast<std::size_t>(t.width) * t.height * 3;
    if (t.width <= 0 || t.height <= 0 || m.payload.size() != want)
      return {Code::kInvalidArgument, where + ": RGB24 payload of " +
                                          std::to_string(m.payload.size()) + " bytes for " +
                                          std::to_string(t.width) + "x" +
                                          std::to_string(t.height) + " (expected " +
                                          std::to_string(want) + ")"};
  }
  const std::string rel = FrameFileName(t);
  const std::string path = s.dir + "/" + rel;
  const std::string folder = fs::path(path).parent_path().string();
  if (!s.made_dirs.count(folder)) {
    ER_RETURN_IF_ERROR(MakeDirs(folder));
    s.made_dirs.insert(folder);
  }
  if (PathExists(path)) {
    // Left by a receiver that stopped between the file and its tag line: keep it if it is
    // this very frame.
    std::uint32_t stored = 0;
    ER_RETURN_IF_ERROR(StoredFrameCrc(path, t, stored).Prefixed(where));
    if (stored != t.payload_crc32c)
      return {Code::kDataLoss, where + ": " + rel + " already exists with different content " +
                                   "(CRC32C " + Hex(stored) + ", this frame " + Hex(crc) +
                                   "); refusing to overwrite it"};
  } else if (t.pass == Pass::kRange) {
    ER_RETURN_IF_ERROR(WriteFileAtomic(path, m.payload));
  } else {
    RgbImage img;
    img.width = t.width;
    img.height = t.height;
    img.data = m.payload;
    ER_RETURN_IF_ERROR(WritePng(path, img));
  }
  ER_RETURN_IF_ERROR(AppendLineDurable(s.dir + "/" + kTagsFile, t.ToJson().dump()));
  s.received[PassName(t.pass)]++;
  o.bytes_written = m.payload.size();
  s.dirty = true;
  const double since =
      std::chrono::duration<double>(SteadyClock::now() - s.last_write).count();
  if (!s.capture_on_disk || since >= options_.capture_refresh_s) return WriteCapture(s);
  return Status::Ok();
}

Status DatasetWriter::StoreAttachment(Session& s, const Message& m, std::uint64_t seq,
                                      StoreOutcome& o) {
  const std::string where = "session " + s.id + " seq " + std::to_string(seq);
  auto it = m.tag.find("name");
  const std::string name = it != m.tag.end() && it->is_string() ? it->get<std::string>() : "";
  if (!IsSafeAttachmentName(name))
    return {Code::kInvalidArgument, where + ": attachment name \"" + name + "\" is not allowed " +
                                        "(a relative path under ground_truth/ or attachments/, " +
                                        "without \"..\")"};
  const std::uint32_t crc = CrcOf(m.payload);
  nlohmann::json& list = s.capture["attachments"];
  if (!list.is_array()) list = nlohmann::json::array();
  for (const auto& a : list)
    if (json::Str(a, "name") == name && json::U32(a, "crc32c") != crc)
      return {Code::kDataLoss, where + ": attachment " + name + " was already stored (seq " +
                                   std::to_string(json::U64(a, "seq")) +
                                   ") with different content; refusing to overwrite it"};
  const std::string path = s.dir + "/" + name;
  ER_RETURN_IF_ERROR(MakeDirs(fs::path(path).parent_path().string()));
  ER_RETURN_IF_ERROR(WriteFileAtomic(path, m.payload));
  list.push_back({{"seq", seq}, {"name", name}, {"bytes", m.payload.size()}, {"crc32c", crc}});
  o.bytes_written = m.payload.size();
  return WriteCapture(s);
}

Status DatasetWriter::StoreEnd(Session& s, const Message& m, std::uint64_t seq, StoreOutcome& o) {
  const std::string where = "session " + s.id + " seq " + std::to_string(seq);
  const std::string status = json::Str(m.tag, "status");
  if (status != "complete" && status != "aborted" && status != "fault")
    return {Code::kInvalidArgument,
            where + ": session end status \"" + status + "\" is not complete, aborted or fault"};
  nlohmann::json end = {{"seq", seq},
                        {"status", status},
                        {"reason", json::Str(m.tag, "reason")},
                        {"frames", json::Field(m.tag, "frames").is_object() ? json::Field(m.tag, "frames") : nlohmann::json::object()}};
  if (auto it = m.tag.find("messages"); it != m.tag.end() && it->is_number_unsigned())
    end["messages"] = *it;
  if (auto it = m.tag.find("missed_steps"); it != m.tag.end() && it->is_number_integer())
    end["missed_steps"] = *it;  // steps the rig's table lost and corrected at the index
  ER_RETURN_IF_ERROR(MakeDirs(s.dir));
  // A bad truth file must not stop the session from ending (the rig would resend the end
  // forever): it is logged and recorded instead.
  if (Status gt = WriteDerivedGroundTruth(s.dir); !gt.ok()) {
    Log("dataset")->error("session {}: ground truth not derived: {}", s.id, gt.ToString());
    s.capture["ground_truth_error"] = gt.message();
  }
  s.capture["end"] = std::move(end);
  s.capture["status"] = status == "complete" ? "complete" : "aborted";
  o.session_ended = true;
  Log("dataset")->info("session {} ended: {}{}", s.id, status,
                       json::Str(m.tag, "reason").empty()
                           ? ""
                           : " (" + json::Str(m.tag, "reason") + ")");
  return WriteCapture(s);
}

Status DatasetWriter::WriteCapture(Session& s) {
  if (!s.capture_on_disk) ER_RETURN_IF_ERROR(MakeDirs(s.dir));
  s.capture["received"] = s.received;
  s.capture["updated_unix_ms"] = UnixMs();
  ER_RETURN_IF_ERROR(WriteFileAtomic(s.dir + "/" + kCaptureFile, s.capture.dump(2) + "\n"));
  s.capture_on_disk = true;
  s.dirty = false;
  s.last_write = SteadyClock::now();
  return Status::Ok();
}

Status DatasetWriter::Flush() {
  Status first;
  for (auto& [id, s] : sessions_) {
    if (!s->dirty) continue;
    Status st = WriteCapture(*s);
    if (!st.ok() && first.ok()) first = st;
  }
  return first;
}

}  // namespace er
