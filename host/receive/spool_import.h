#pragma once
// Ingests a rig's spool folder (<spool>/<session_id>/<seq:012>.msg, the exact wire bytes of each
// message) into the dataset root, as if the messages had arrived over TCP: for a rig without a
// network link to the host (a sealed test guest, a card carried over by hand). Every file is
// decoded and checked like a received message; a bad file is named and skipped, the rest stored.
#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace er {

struct SpoolImportResult {
  std::uint64_t messages = 0;    // stored (new or duplicate)
  std::uint64_t frames = 0;      // of which frames
  std::uint64_t duplicates = 0;  // already in the dataset
  std::vector<std::string> bad_files;  // "path: what was wrong"
  std::vector<std::string> sessions_ended;  // session folders whose end was stored
};

// Fails only when the spool folder cannot be read or the dataset cannot be written.
Status ImportSpool(const std::string& spool_dir, const std::string& out_dir, SpoolImportResult& out);

}  // namespace er
