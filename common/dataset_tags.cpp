#include "common/dataset_tags.h"

#include <filesystem>

#include "common/atomic_file.h"

namespace er {

bool PathExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

Status ReadTagLines(const std::string& path, TagLines& out) {
  if (!PathExists(path)) return {Code::kNotFound, path + ": not found"};
  std::string text;
  ER_RETURN_IF_ERROR(ReadFile(path, text));
  const std::string name = std::filesystem::path(path).filename().string();
  TagLines result;
  std::size_t pos = 0;
  std::size_t line_no = 0;
  while (pos < text.size()) {
    ++line_no;
    const std::size_t nl = text.find('\n', pos);
    const bool has_newline = nl != std::string::npos;
    const std::string line = text.substr(pos, has_newline ? nl - pos : std::string::npos);
    pos = has_newline ? nl + 1 : text.size();
    const std::string where = name + " line " + std::to_string(line_no);
    if (!has_newline) {
      result.torn_tail = true;
      result.problems.push_back(where + ": torn last line (" + std::to_string(line.size()) +
                                " bytes without a newline: the receiver stopped while writing it)");
      break;
    }
    result.good_bytes = pos;
    if (line.empty()) {
      result.problems.push_back(where + ": empty line");
      continue;
    }
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) {
      result.problems.push_back(where + ": not valid JSON");
      continue;
    }
    TagLine t;
    t.line = line_no;
    const Status s = FrameTag::FromJson(j, t.tag);
    if (!s.ok()) {
      result.problems.push_back(where + ": " + s.message());
      continue;
    }
    result.tags.push_back(std::move(t));
  }
  out = std::move(result);
  return Status::Ok();
}

}  // namespace er
