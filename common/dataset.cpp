#include "common/dataset.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>

#include "common/atomic_file.h"
#include "common/crc32c.h"
#include "common/dataset_json.h"
#include "common/dataset_tags.h"
#include "common/image_io.h"
#include "common/json_reader.h"

namespace er {
namespace fs = std::filesystem;
namespace {

const char* FolderOf(Pass p) { return PassName(p); }
const char* ExtensionOf(Pass p) { return p == Pass::kRange ? ".ply" : ".png"; }

std::string Hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return buf;
}

// "5", "5-9": runs of consecutive seqs, so a long gap is one line.
std::vector<std::string> Runs(const std::vector<std::uint64_t>& seqs) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < seqs.size();) {
    std::size_t j = i;
    while (j + 1 < seqs.size() && seqs[j + 1] == seqs[j] + 1) ++j;
    out.push_back(i == j ? std::to_string(seqs[i])
                         : std::to_string(seqs[i]) + "-" + std::to_string(seqs[j]));
    i = j + 1;
  }
  return out;
}

std::map<std::string, int> Counts(const nlohmann::json& j) {
  std::map<std::string, int> out;
  if (!j.is_object()) return out;
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.value().is_number_integer()) out[it.key()] = it.value().get<int>();
  return out;
}

bool GetSeq(const nlohmann::json& j, const char* key, std::uint64_t& out) {
  if (!j.is_object()) return false;
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned()) return false;
  out = it->get<std::uint64_t>();
  return true;
}

void ReadCapture(const std::string& dir, Dataset& d) {
  const std::string path = dir + "/" + kCaptureFile;
  if (!PathExists(path)) {
    d.problems.push_back(std::string(kCaptureFile) + ": missing");
    return;
  }
  nlohmann::json j;
  Status s = ReadJsonFile(path, j);
  if (!s.ok() || !j.is_object()) {
    d.problems.push_back(std::string(kCaptureFile) + ": unreadable (" +
                         (s.ok() ? std::string("not a JSON object") : s.message()) + ")");
    return;
  }
  d.capture = j;
  CaptureSummary& sum = d.summary;
  sum.session_id = json::Str(j, "session_id");
  sum.status = json::Str(j, "status");
  sum.profile = json::Str(j, "profile");
  if (sum.status != "receiving" && sum.status != "complete" && sum.status != "aborted")
    d.problems.push_back(std::string(kCaptureFile) + ": status is \"" + sum.status +
                         "\", expected receiving, complete or aborted");
  if (j.contains("end") && j["end"].is_object()) {
    sum.expected = Counts(json::Field(j["end"], "frames"));
    sum.reason = json::Str(j["end"], "reason");
  } else if (sum.status != "receiving") {
    d.problems.push_back(std::string(kCaptureFile) + ": status is " + sum.status +
                         " but there is no session-end record");
  }
}

void ReadJsonSide(const std::string& dir, const char* name, nlohmann::json& out, Dataset& d) {
  const std::string path = dir + "/" + name;
  if (!PathExists(path)) {
    d.problems.push_back(std::string(name) + ": missing (the session start stored it)");
    return;
  }
  Status s = ReadJsonFile(path, out);
  if (!s.ok()) d.problems.push_back(std::string(name) + ": unreadable (" + s.message() + ")");
}

// The stored file of a frame against its tag: pixels (PNG) or bytes (PLY) by CRC32C.
void CheckFrameFile(Dataset& d, const FrameTag& t) {
  auto& problems = d.problems;
  const std::string rel = FrameFileName(t);
  const std::string path = d.PathOf(t);
  const std::string who = rel + " (seq " + std::to_string(t.seq) + ")";
  if (!PathExists(path)) {
    problems.push_back(who + ": missing");
    return;
  }
  std::uint32_t crc = 0;
  if (t.pass == Pass::kRange) {
    std::string bytes;
    if (Status s = ReadFile(path, bytes); !s.ok()) {
      problems.push_back(who + ": unreadable (" + s.message() + ")");
      return;
    }
    crc = Crc32c(0, bytes.data(), bytes.size());
  } else {
    RgbImage img;
    if (Status s = ReadPng(path, img); !s.ok()) {
      problems.push_back(who + ": unreadable (" + s.message() + ")");
      return;
    }
    if (img.width != t.width || img.height != t.height) {
      problems.push_back(who + ": image is " + std::to_string(img.width) + "x" +
                         std::to_string(img.height) + ", the tag says " +
                         std::to_string(t.width) + "x" + std::to_string(t.height));
      return;
    }
    crc = Crc32c(0, img.data.data(), img.data.size());
  }
  if (crc != t.payload_crc32c)
    problems.push_back(who + ": CRC32C " + Hex(crc) + " differs from the tag's " +
                       Hex(t.payload_crc32c) + " (the file was changed or damaged)");
}

void CheckExtraFiles(Dataset& d) {
  std::set<std::string> referenced;
  for (const FrameTag& t : d.tags) referenced.insert(FrameFileName(t));
  for (Pass p : {Pass::kColour, Pass::kRange, Pass::kCalibration}) {
    const fs::path folder = fs::path(d.dir) / FolderOf(p);
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(folder, ec)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    for (const std::string& name : names) {
      const std::string rel = std::string(FolderOf(p)) + "/" + name;
      if (referenced.count(rel)) continue;
      if (name.find(".tmp.") != std::string::npos)
        d.problems.push_back(rel + ": leftover temporary file of an interrupted write");
      else
        d.problems.push_back(rel + ": extra file, no tag in " + kTagsFile + " refers to it");
    }
  }
}

void CheckAttachments(Dataset& d) {
  const nlohmann::json& att = json::Field(d.capture, "attachments");
  if (!att.is_array()) return;
  for (const auto& a : att) {
    const std::string name = json::Str(a, "name");
    if (!IsSafeAttachmentName(name)) {
      d.problems.push_back(std::string(kCaptureFile) + ": attachment with an unsafe name \"" +
                           name + "\"");
      continue;
    }
    std::string bytes;
    if (!ReadFile(d.dir + "/" + name, bytes).ok()) {
      d.problems.push_back(name + " (attachment): missing");
      continue;
    }
    const std::uint32_t crc = Crc32c(0, bytes.data(), bytes.size());
    if (a.contains("crc32c") && a["crc32c"].is_number_unsigned() &&
        a["crc32c"].get<std::uint32_t>() != crc)
      d.problems.push_back(name + " (attachment): CRC32C " + Hex(crc) + " differs from the " +
                           "recorded " + Hex(a["crc32c"].get<std::uint32_t>()));
  }
}

// Every seq of the session must be stored: frames, the start, the attachments and the end.
void CheckSeqs(Dataset& d) {
  std::set<std::uint64_t> known;
  for (const FrameTag& t : d.tags) known.insert(t.seq);
  std::uint64_t s = 0;
  if (GetSeq(d.capture, "start_seq", s)) known.insert(s);
  const nlohmann::json& att = json::Field(d.capture, "attachments");
  if (att.is_array())
    for (const auto& a : att)
      if (GetSeq(a, "seq", s)) known.insert(s);
  std::uint64_t end_seq = 0;
  std::uint64_t messages = 0;
  const nlohmann::json& end = json::Field(d.capture, "end");
  const bool have_end = GetSeq(end, "seq", end_seq);
  if (have_end) known.insert(end_seq);
  const bool have_count = GetSeq(end, "messages", messages);
  if (known.empty()) return;
  const std::uint64_t upto = have_count ? messages : *known.rbegin() + 1;
  d.missing_seqs.clear();
  for (std::uint64_t q = 0; q < upto; ++q)
    if (!known.count(q)) d.missing_seqs.push_back(q);
  if (!d.missing_seqs.empty()) {
    std::string list;
    for (const std::string& r : Runs(d.missing_seqs)) list += (list.empty() ? "" : ", ") + r;
    d.problems.push_back("missing seq" + std::string(d.missing_seqs.size() == 1 ? " " : "s ") +
                         list + " (" + std::to_string(d.missing_seqs.size()) + " of " +
                         std::to_string(upto) + " messages not stored)");
  }
  if (have_count) {
    std::vector<std::uint64_t> beyond;
    for (std::uint64_t q : known)
      if (q >= messages) beyond.push_back(q);
    if (!beyond.empty())
      d.problems.push_back("seq " + std::to_string(beyond.front()) +
                           (beyond.size() > 1 ? " (and more)" : "") +
                           " is past the session end, which counts " + std::to_string(messages) +
                           " messages");
  }
  if (have_end && have_count && end_seq + 1 != messages)
    d.problems.push_back("session end has seq " + std::to_string(end_seq) + " but counts " +
                         std::to_string(messages) + " messages (it should be the last one)");
}

void CheckCounts(Dataset& d) {
  if (!d.capture.contains("end")) return;
  std::set<std::string> passes;
  for (const auto& [p, n] : d.summary.expected) passes.insert(p);
  for (const auto& [p, n] : d.summary.received) passes.insert(p);
  for (const std::string& p : passes) {
    const int want = d.summary.expected.count(p) ? d.summary.expected.at(p) : 0;
    const int have = d.summary.received.count(p) ? d.summary.received.at(p) : 0;
    if (want != have)
      d.problems.push_back(p + ": " + std::to_string(have) + " frame" + (have == 1 ? "" : "s") +
                           " stored, the session end says " + std::to_string(want));
  }
}

}  // namespace

std::string FrameFileName(const FrameTag& tag) {
  char seq[32];
  std::snprintf(seq, sizeof seq, "%06llu", static_cast<unsigned long long>(tag.seq));
  return std::string(FolderOf(tag.pass)) + "/" + seq + ExtensionOf(tag.pass);
}

bool IsSafeAttachmentName(const std::string& name) {
  if (name.empty() || name.size() > 255) return false;
  if (name.rfind("ground_truth/", 0) != 0 && name.rfind("attachments/", 0) != 0) return false;
  for (char c : name)
    if (c == '\\' || c == '\0' || static_cast<unsigned char>(c) < 0x20) return false;
  // Every component must be a plain name: no "", ".", ".." (so no "//", no trailing "/").
  std::size_t pos = 0;
  while (pos <= name.size()) {
    const std::size_t slash = name.find('/', pos);
    const std::string part =
        name.substr(pos, slash == std::string::npos ? std::string::npos : slash - pos);
    if (part.empty() || part == "." || part == "..") return false;
    if (slash == std::string::npos) break;
    pos = slash + 1;
  }
  return true;
}

std::vector<const FrameTag*> Dataset::Frames(Pass pass, int light_id) const {
  std::vector<const FrameTag*> out;
  for (const FrameTag& t : tags)
    if (t.pass == pass && (light_id < 0 || t.light_id == light_id)) out.push_back(&t);
  std::stable_sort(out.begin(), out.end(), [](const FrameTag* a, const FrameTag* b) {
    return a->step_index != b->step_index ? a->step_index < b->step_index : a->seq < b->seq;
  });
  return out;
}

std::string Dataset::PathOf(const FrameTag& tag) const { return dir + "/" + FrameFileName(tag); }

Status OpenDataset(const std::string& dir, Dataset& out, bool check) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {Code::kNotFound, dir + ": no such folder"};
  const std::string tags_path = dir + "/" + kTagsFile;
  if (!PathExists(dir + "/" + kCaptureFile) && !PathExists(tags_path))
    return {Code::kNotFound, dir + ": not a capture folder (no " + std::string(kCaptureFile) +
                                 " and no " + kTagsFile + ")"};
  Dataset d;
  d.dir = dir;
  ReadCapture(dir, d);
  if (d.capture.contains("start_seq")) {
    ReadJsonSide(dir, kRigConfigFile, d.rig_config, d);
    ReadJsonSide(dir, kCalibrationFile, d.calibration, d);
  }

  TagLines lines;
  if (Status s = ReadTagLines(tags_path, lines); !s.ok() && s.code() != Code::kNotFound)
    d.problems.push_back(std::string(kTagsFile) + ": unreadable (" + s.message() + ")");
  for (std::string& p : lines.problems) d.problems.push_back(std::move(p));
  std::map<std::uint64_t, std::size_t> line_of;
  for (TagLine& l : lines.tags) {
    const std::string where = std::string(kTagsFile) + " line " + std::to_string(l.line);
    if (d.summary.session_id.empty()) d.summary.session_id = l.tag.session_id;
    if (l.tag.session_id != d.summary.session_id) {
      d.problems.push_back(where + ": seq " + std::to_string(l.tag.seq) + " belongs to session " +
                           l.tag.session_id + ", not " + d.summary.session_id);
      continue;
    }
    auto [it, fresh] = line_of.emplace(l.tag.seq, l.line);
    if (!fresh) {
      d.problems.push_back(where + ": seq " + std::to_string(l.tag.seq) +
                           " is stored twice (also line " + std::to_string(it->second) + ")");
      continue;
    }
    d.summary.received[PassName(l.tag.pass)]++;
    d.tags.push_back(std::move(l.tag));
  }
  std::sort(d.tags.begin(), d.tags.end(),
            [](const FrameTag& a, const FrameTag& b) { return a.seq < b.seq; });

  CheckSeqs(d);
  CheckCounts(d);
  if (check) {
    for (const FrameTag& t : d.tags) CheckFrameFile(d, t);
    CheckExtraFiles(d);
    CheckAttachments(d);
  }
  out = std::move(d);
  return Status::Ok();
}

}  // namespace er
