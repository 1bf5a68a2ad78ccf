#pragma once
// The etex subcommands (one file each) and what they share.
#include <string>

#include <CLI/CLI.hpp>

namespace er {

constexpr int kExitOk = 0;
constexpr int kExitProblems = 1;  // ran, but found problems / a stage failed
constexpr int kExitUsage = 2;     // bad arguments, or the input is not what was asked for

int RunReceive(int argc, char** argv);
int RunInfo(int argc, char** argv);
int RunDemo(int argc, char** argv);
int RunCompress(int argc, char** argv);
int RunSynth(int argc, char** argv);
int RunAlign(int argc, char** argv);
int RunEvalAlign(int argc, char** argv);
int RunReport(int argc, char** argv);
int RunEvalInterp(int argc, char** argv);
int RunHull(int argc, char** argv);
int RunImport(int argc, char** argv);
int RunReconstruct(int argc, char** argv);
int RunInterp(int argc, char** argv);
int RunSimplify(int argc, char** argv);
int RunCalibrate(int argc, char** argv);
int RunExport(int argc, char** argv);

// CLI11's NonNegativeNumber / PositiveNumber print DBL_MAX in their message; these say what
// they want.
inline CLI::Validator NonNegative() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        try {
          if (std::stod(s) >= 0) return {};
        } catch (const std::exception&) {
        }
        return "expected a number >= 0, got " + s;
      },
      "NUMBER>=0");
}
inline CLI::Validator Positive() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        try {
          if (std::stod(s) > 0) return {};
        } catch (const std::exception&) {
        }
        return "expected a number > 0, got " + s;
      },
      "NUMBER>0");
}

// Parses a subcommand's arguments. Returns -1 to go on, else the exit code to return:
// 0 after --help, kExitUsage (with CLI11's message) for a bad argument.
int ParseCli(CLI::App& app, int argc, char** argv);
// The same, after adding --log-level (bound to `log_level`) and then applying it; a bad level
// spec also gives kExitUsage, with a message.
int ParseCli(CLI::App& app, int argc, char** argv, std::string& log_level);
// Adds --log-level to `app`; call ApplyLogLevel after parsing.
void AddLogLevel(CLI::App& app, std::string& spec);
// false (and a message on stderr) when the spec is bad.
bool ApplyLogLevel(const std::string& spec);

}  // namespace er
