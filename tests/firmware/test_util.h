#pragma once
// Small helpers shared by the firmware tests: a temporary folder and spooled test messages.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "common/wire.h"
#include "firmware/spool.h"

namespace er::test {

// The command that starts one of the build's programs: its path, behind the emulator these tests
// themselves run under in a cross build (ER_TEST_EMULATOR, CMAKE_CROSSCOMPILING_EMULATOR's
// words joined by '|'): a process under qemu-user cannot exec a foreign binary without binfmt_misc.
inline std::vector<std::string> ProgramCommand(const std::string& path) {
  std::vector<std::string> cmd;
#ifdef ER_TEST_EMULATOR
  const std::string emulator = ER_TEST_EMULATOR;
  for (std::size_t at = 0; at <= emulator.size();) {
    const std::size_t end = std::min(emulator.find('|', at), emulator.size());
    if (end > at) cmd.push_back(emulator.substr(at, end - at));
    at = end + 1;
  }
#endif
  cmd.push_back(path);
  return cmd;
}

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "er-fw-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A frame-like message with a payload that depends on (session, seq), so a mix-up shows.
inline std::vector<std::uint8_t> TestPayload(const std::string& session, std::uint64_t seq,
                                             std::size_t size) {
  std::vector<std::uint8_t> p(size);
  std::uint32_t x = static_cast<std::uint32_t>(seq * 2654435761u) ^ static_cast<std::uint32_t>(session.size());
  for (auto& b : p) {
    x = x * 1103515245u + 12345u;
    b = static_cast<std::uint8_t>(x >> 24);
  }
  return p;
}

inline Status PutTestMessage(Spool& spool, const std::string& session, std::uint64_t seq,
                             MessageType type = MessageType::kFrame, std::size_t size = 1000) {
  const nlohmann::json tag = {{"session_id", session}, {"seq", seq}, {"test", true}};
  const std::vector<std::uint8_t> payload = TestPayload(session, seq, size);
  const std::vector<std::uint8_t> prefix = EncodePrefix(type, tag.dump(), payload);
  return spool.Put(session, seq, type, prefix, payload);
}

inline std::unique_ptr<Spool> OpenSpool(const std::string& dir) {
  SpoolOptions o;
  o.dir = dir;
  o.min_free_bytes = 0;
  std::unique_ptr<Spool> s;
  Status st = Spool::Open(o, s);
  if (!st.ok()) return nullptr;
  return s;
}

}  // namespace er::test
