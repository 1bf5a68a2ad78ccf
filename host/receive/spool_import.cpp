#include "host/receive/spool_import.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/dataset_writer.h"
#include "common/wire.h"

namespace er {
namespace fs = std::filesystem;

Status ImportSpool(const std::string& spool_dir, const std::string& out_dir, SpoolImportResult& out) {
  std::error_code ec;
  if (!fs::is_directory(spool_dir, ec))
    return {Code::kNotFound, spool_dir + ": not a spool folder"};
  std::vector<fs::path> sessions;
  for (const auto& e : fs::directory_iterator(spool_dir, ec))
    if (e.is_directory()) sessions.push_back(e.path());
  if (ec) return {Code::kIo, spool_dir + ": " + ec.message()};
  std::sort(sessions.begin(), sessions.end());
  DatasetWriter writer(out_dir);
  for (const fs::path& dir : sessions) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file() && e.path().extension() == ".msg") files.push_back(e.path());
    // The names are zero-padded sequence numbers, so name order is send order.
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      std::ifstream in(f, std::ios::binary);
      const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                            std::istreambuf_iterator<char>());
      if (!in.good() && !in.eof()) {
        out.bad_files.push_back(f.string() + ": unreadable");
        continue;
      }
      Message m;
      if (WireError e = Decode(bytes, WireLimits{}, m); e != WireError::kNone) {
        out.bad_files.push_back(WireStatus(e, f.string()).message());
        continue;
      }
      StoreOutcome o;
      if (Status s = writer.Store(m, &o); !s.ok()) {
        if (s.code() == Code::kIo) return s;
        out.bad_files.push_back(f.string() + ": " + s.message());
        continue;
      }
      ++out.messages;
      if (o.duplicate) ++out.duplicates;
      if (m.type == MessageType::kFrame) ++out.frames;
      if (o.session_ended) out.sessions_ended.push_back(o.session_dir);
    }
  }
  return writer.Flush();
}

}  // namespace er
