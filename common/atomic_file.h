#pragma once
// Every file the project writes goes through here: written to a temporary name in the same
// folder, fsync'd, renamed over the target and the folder fsync'd, so a crash leaves either the
// old file or the new one, never half of one.
#include <cstdint>
#include <span>
#include <string>

#include "common/status.h"

namespace er {

Status WriteFileAtomic(const std::string& path, std::span<const std::uint8_t> bytes);
Status WriteFileAtomic(const std::string& path, const std::string& text);
// Two spans back to back (a wire prefix and a payload) without joining them in memory.
Status WriteFileAtomic(const std::string& path, std::span<const std::uint8_t> a,
                       std::span<const std::uint8_t> b);
Status ReadFile(const std::string& path, std::string& out);
// Appends one line and fsyncs (tags.jsonl): a torn last line is detected by the reader.
Status AppendLineDurable(const std::string& path, const std::string& line);
// mkdir -p, then fsync of the parent so the new folder survives a crash.
Status MakeDirs(const std::string& path);

}  // namespace er
