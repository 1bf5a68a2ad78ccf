#pragma once
// Reading tags.jsonl line by line, shared by the checking reader (OpenDataset) and the writer
// when it resumes a capture folder.
#include <cstddef>
#include <string>
#include <vector>

#include "common/frame_tag.h"
#include "common/status.h"

namespace er {

struct TagLine {
  FrameTag tag;
  std::size_t line = 0;  // 1-based line number in tags.jsonl
};

struct TagLines {
  std::vector<TagLine> tags;          // the good lines, in file order
  std::vector<std::string> problems;  // one per bad line: "tags.jsonl line 7: ..."
  // The last line has no newline: a receiver stopped in the middle of appending it. Such a line
  // was never acknowledged, so the rig still has that frame.
  bool torn_tail = false;
  std::size_t good_bytes = 0;         // length of the file up to and including its last newline
};

// std::filesystem::exists without the exception it throws on EACCES and the like (the capture
// path returns Status): an unreadable path counts as absent, and its reader reports why.
bool PathExists(const std::string& path);

// kNotFound when the file is absent; a bad line is a problem, not a failure.
Status ReadTagLines(const std::string& path, TagLines& out);

}  // namespace er
