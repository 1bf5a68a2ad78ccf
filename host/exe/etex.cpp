// etex: the host tool. A table of subcommands, each parsing its own options (host/exe/<name>.cpp).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "common/log.h"
#include "common/status.h"
#include "host/exe/commands.h"

namespace er {
namespace {

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  const char* help;
};

const Command kCommands[] = {
    {"receive", &RunReceive, "receive a capture from the rig and write the dataset"},
    {"info", &RunInfo, "summarise and check a capture folder"},
    {"demo", &RunDemo, "run the simulated rig (rigd) against an in-process receiver"},
    {"compress", &RunCompress, "cells, per-cell eigenspace compression, model file and metrics"},
    {"synth", &RunSynth, "synthesise a captured pose from a model"},
    {"align", &RunAlign, "align every colour frame to the model (mutual information)"},
    {"eval-align", &RunEvalAlign, "score the alignment against a capture's ground truth"},
    {"report", &RunReport, "HTML report: Table 1 row, Figures 4 and 6, frames, k per cell"},
    {"eval-interp", &RunEvalInterp, "held-out interpolation against nearest-view and cross-fade baselines"},
    {"hull", &RunHull, "visual hull from calibrated colour frames (silhouettes, carving)"},
    {"import", &RunImport, "bring range scans, point clouds, meshes, Middlebury views or a COLMAP model into a dataset"},
    {"export", &RunExport, "write a COLMAP model, nerfstudio transforms, glTF, STL or OBJ of the capture"},
    {"reconstruct", &RunReconstruct, "build the mesh from the capture's range pass"},
    {"interp", &RunInterp, "render interpolated poses (eigenspace interpolation) every --step degrees"},
    {"simplify", &RunSimplify, "decimate a mesh for the appearance model (fewer, larger cells)"},
    {"calibrate", &RunCalibrate, "camera intrinsics from board photos; printable board SVGs"},
};

void Usage(std::FILE* out) {
  std::fprintf(out, "usage: etex <command> [options]   (etex <command> --help for its options)\n"
                    "commands:\n");
  for (const Command& c : kCommands) std::fprintf(out, "  %-9s %s\n", c.name, c.help);
}

}  // namespace

int ParseCli(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  return -1;
}

void AddLogLevel(CLI::App& app, std::string& spec) {
  app.add_option("--log-level", spec,
                 "log level: trace|debug|info|warn|error|off, or per category "
                 "(\"receive=debug,dataset=warn\")")
      ->capture_default_str();
}

bool ApplyLogLevel(const std::string& spec) {
  if (SetLogLevels(spec)) return true;
  std::fprintf(stderr, "--log-level: \"%s\" is not a log level spec\n", spec.c_str());
  return false;
}

int ParseCli(CLI::App& app, int argc, char** argv, std::string& log_level) {
  AddLogLevel(app, log_level);
  if (int rc = ParseCli(app, argc, argv); rc >= 0) return rc;
  return ApplyLogLevel(log_level) ? -1 : kExitUsage;
}

}  // namespace er

int main(int argc, char** argv) {
  using namespace er;
  if (argc < 2) {
    Usage(stderr);
    return kExitUsage;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    Usage(stdout);
    return kExitOk;
  }
  for (const Command& c : kCommands) {
    if (name != c.name) continue;
    try {
      return c.run(argc - 1, argv + 1);
    } catch (const Error& e) {
      std::fprintf(stderr, "etex %s: %s: %s\n", c.name, CodeName(e.code()), e.what());
      return e.code() == Code::kInvalidArgument ? kExitUsage : kExitProblems;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "etex %s: %s\n", c.name, e.what());
      return kExitProblems;
    }
  }
  std::fprintf(stderr, "etex: unknown command \"%s\"\n", name.c_str());
  Usage(stderr);
  return kExitUsage;
}
