// etex receive --listen HOST:PORT --out DIR   |   etex receive --from-spool SPOOL --out DIR
#include <cstdio>

#include "host/exe/commands.h"
#include "host/receive/receiver.h"
#include "host/receive/spool_import.h"

namespace er {

int RunReceive(int argc, char** argv) {
  ReceiverOptions o;
  o.stop_on_signals = true;
  std::string log_level = "info", from_spool;
  CLI::App app{"Receive a capture from the rig: store every message in the dataset folder and "
               "acknowledge it once it is on disk. SIGINT/SIGTERM stop it cleanly. With "
               "--from-spool, ingest a rig's spool folder from disk instead of listening.",
               "etex receive"};
  app.add_option("--listen", o.listen, "HOST:PORT to listen on; port 0 picks a free port")
      ->capture_default_str();
  app.add_option("--out", o.out_dir, "dataset root: each session becomes <out>/<session_id>/")
      ->capture_default_str();
  app.add_flag("--once", o.once, "exit after the first session has ended");
  app.add_option("--idle-timeout", o.idle_timeout_s,
                 "exit after this many seconds without a message (0: never)")
      ->capture_default_str()
      ->check(NonNegative());
  app.add_option("--progress-every", o.progress_every, "log progress every N frames")
      ->capture_default_str()
      ->check(Positive());
  app.add_option("--from-spool", from_spool,
                 "a rig's spool folder (<spool>/<session>/<seq>.msg) to ingest instead of listening");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  if (!from_spool.empty()) {
    SpoolImportResult r;
    if (Status s = ImportSpool(from_spool, o.out_dir, r); !s.ok()) {
      std::fprintf(stderr, "etex receive: %s\n", s.ToString().c_str());
      return s.code() == Code::kNotFound ? kExitUsage : kExitProblems;
    }
    for (const std::string& d : r.sessions_ended) std::printf("session ended: %s\n", d.c_str());
    for (const std::string& b : r.bad_files) std::fprintf(stderr, "etex receive: skipped %s\n", b.c_str());
    std::printf("stored %llu frames (%llu messages, %llu already there) from %s; %zu bad files\n",
                static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.messages),
                static_cast<unsigned long long>(r.duplicates), from_spool.c_str(), r.bad_files.size());
    return r.bad_files.empty() ? kExitOk : kExitProblems;
  }
  if (Status s = o.Check(); !s.ok()) {
    std::fprintf(stderr, "etex receive: %s\n", s.message().c_str());
    return kExitUsage;
  }
  o.on_listening = [](std::uint16_t port) {
    std::printf("listening on port %u\n", static_cast<unsigned>(port));
    std::fflush(stdout);
  };
  o.on_session_end = [](const SessionEndEvent& e) {
    std::printf("session %s ended: %s\n", e.session_id.c_str(), e.session_dir.c_str());
    std::fflush(stdout);
  };
  Receiver receiver(o);
  const Status s = receiver.Run();
  if (!s.ok()) {
    std::fprintf(stderr, "etex receive: %s\n", s.ToString().c_str());
    return s.code() == Code::kInvalidArgument ? kExitUsage : kExitProblems;
  }
  const ReceiverStats st = receiver.Stats();
  std::printf("stored %llu frames (%llu messages, %llu duplicates re-acknowledged, %llu "
              "connections rejected)\n",
              static_cast<unsigned long long>(st.frames),
              static_cast<unsigned long long>(st.messages),
              static_cast<unsigned long long>(st.duplicates),
              static_cast<unsigned long long>(st.rejected));
  return kExitOk;
}

}  // namespace er
