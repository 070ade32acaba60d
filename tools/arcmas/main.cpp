// arcmas: run and check co-simulation experiments defined in YAML.
//   arcmas [-q|-v] run SCENARIO.yaml ARCHITECTURE.yaml [--out DIR] [--set k=v]... [--seed N] [--force]
//   arcmas [-q|-v] validate FILE...   (or SCENARIO ARCHITECTURE, checked together)
//   arcmas [-q|-v] plot RUN_DIR... [-o DIR] [--label NAME]...
//   arcmas [-q|-v] compare SCENARIO.yaml ARCH.yaml... [--seeds LIST] [--jobs N] [--out DIR] [--set k=v]... [--force]
//   arcmas [-q|-v] sweep CAMPAIGN.yaml --out DIR [--jobs N] [--shard K/N] [--emit-slurm ...]
//   arcmas [-q|-v] collect DIR [--by KEYS]
//   arcmas [-q|-v] replay RUN_DIR [--out DIR] [--force] [--strict]
//   arcmas [-q|-v] resume RUN_DIR
//   arcmas [-q|-v] diff RUN_A RUN_B [--signals LIST] [--tol X] [--json]
//   arcmas plugins [--plugin-path DIR]...
//   arcmas describe PLUGIN... [--plugin-path DIR]...
//   arcmas [-q|-v] check-solver SCENARIO.yaml ARCHITECTURE.yaml [--set k=v]... [--reference-rtol X] [--reference-atol X]
// One file per subcommand (run_command.cpp, validate_command.cpp, ...), each
// registering itself with a CommandRegistration (cli.hpp); the exit codes
// are in base/errors.hpp.
#include <algorithm>
#include <exception>
#include <utility>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli.hpp"
#include "output/log.hpp"

namespace arcmas::cli {

std::string& invoked_command_line() {
  static std::string line;
  return line;
}

namespace {

struct Registered {
  int rank;
  AddCommand add;
  std::string parent;
};

std::vector<Registered>& registry() {
  static std::vector<Registered> commands;
  return commands;
}

}  // namespace

CommandRegistration::CommandRegistration(int rank, AddCommand add, const char* parent) {
  registry().push_back({rank, add, parent ? parent : ""});
}

std::vector<Command> add_registered_commands(CLI::App& app, const std::string& parent) {
  std::vector<Registered> sorted;
  for (const Registered& r : registry())
    if (r.parent == parent) sorted.push_back(r);
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.rank < b.rank; });
  std::vector<Command> out;
  for (const Registered& r : sorted) out.push_back(r.add(app));
  return out;
}

}  // namespace arcmas::cli

namespace {

// argv as a shell would read it back: words with anything but plain
// characters in single quotes.
std::string shell_words(int argc, char** argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) {
    const std::string w = argv[i];
    const bool plain = !w.empty() && w.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789-_./=:,+@%") == std::string::npos;
    std::string quoted = "'";
    for (char c : w) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    out += (i ? " " : "") + (plain ? w : quoted + "'");
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace arcmas;
  using namespace arcmas::cli;
  CLI::App app{"arcmas: deterministic co-simulation of selector-chain control with agent plugins"};
  app.require_subcommand(1);
  // Subcommands hand options they do not know to the app, so -q and -v may
  // come before or after the subcommand.
  app.fallthrough();
  app.set_version_flag("--version", std::string("arcmas ") + ARCMAS_CLI_VERSION, "Print the version and exit");
  app.footer(fmt::format("Exit codes: {} complete, {} run-time failure, {} bad input.", int{kComplete},
                         int{kRunFailed}, int{kBadInput}));
  bool quiet = false;
  bool verbose = false;
  auto* quiet_flag =
      app.add_flag("-q,--quiet", quiet, "Print warnings and errors only (no progress or information lines)");
  app.add_flag("-v,--verbose", verbose, "Print debug messages too")->excludes(quiet_flag);

  const std::vector<Command> commands = add_registered_commands(app);
  invoked_command_line() = shell_words(argc, argv);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version end here too, successfully.
    if (e.get_exit_code() == 0) return app.exit(e) == 0 ? kComplete : kBadInput;
    // One line, as every other error; CLI11's own format takes two.
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  }
  arcmas::set_log_level(quiet     ? arcmas::LogLevel::warning
                        : verbose ? arcmas::LogLevel::debug
                                  : arcmas::LogLevel::info);
  // The commands report their own errors; what escapes one anyway (a bug, or
  // input no check foresaw) still ends as one line and an exit code, not as
  // std::terminate's abort.
  try {
    for (const auto& command : commands)
      if (*command.app) return command.run();
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kRunFailed;
  }
  return kComplete;
}
