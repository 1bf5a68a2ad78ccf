// etex info DIR [--json]
#include <cstdio>

#include "common/dataset.h"
#include "host/exe/commands.h"
#include "host/info/info.h"

namespace er {

int RunInfo(int argc, char** argv) {
  std::string dir;
  bool json = false;
  bool no_verify = false;
  std::string log_level = "warn";
  CLI::App app{"Summarise and check a capture folder: frames per pass and light, angle "
               "coverage, gaps, session status and every problem found. Exit 0 when the "
               "capture is sound and complete, 1 when problems are found, 2 when DIR is not a "
               "capture.",
               "etex info"};
  app.add_option("dir", dir, "the capture folder (<out>/<session_id>)")->required();
  app.add_flag("--json", json, "print the summary as one JSON object");
  app.add_flag("--no-verify", no_verify,
               "skip checking the stored files (presence, CRC32C): faster, checks the tags only");
  if (int rc = ParseCli(app, argc, argv, log_level); rc >= 0) return rc;
  Dataset d;
  if (Status s = OpenDataset(dir, d, !no_verify); !s.ok()) {
    std::fprintf(stderr, "etex info: %s\n", s.message().c_str());
    return kExitUsage;
  }
  const InfoReport r = BuildInfo(d);
  if (json)
    std::printf("%s\n", InfoToJson(r).dump(2).c_str());
  else
    std::printf("%s", FormatInfo(r).c_str());
  return r.ExitCode();
}

}  // namespace er
