// What the arcmas subcommands share: the exit codes, and how a subcommand
// is declared (its options on the app) and then run.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "base/errors.hpp"
#include "base/run_status.hpp"

#include "run/experiment.hpp"

namespace arcmas::cli {

/** Run @p body and turn what it throws into an exit code, with one
 *  "error: ..." line: a ConfigError (located bad input) is kBadInput,
 *  anything else kRunFailed. */
template <class Body>
ExitCode run_reporting_errors(Body&& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kRunFailed;
  }
}

/** The command line as it was given (set by main; shown in compare's report). */
std::string& invoked_command_line();

/** A subcommand: add_*_command() declares it and its options on the app;
 *  main() calls run() when the command line chose it. */
struct Command {
  CLI::App* app{nullptr};
  std::function<ExitCode()> run;
};

/** Declares a subcommand on the app; one per *_command.cpp. */
using AddCommand = Command (*)(CLI::App& app);

/** A subcommand's place in the program: each *_command.cpp holds one, at
 *  namespace scope, so that adding a command is adding its file. @p rank
 *  orders the commands in `arcmas --help` (lower first). */
struct CommandRegistration {
  /** @p parent: the name of the command this one is a subcommand of (as
   *  `design analyse` is of `design`); none for a top-level command. */
  CommandRegistration(int rank, AddCommand add, const char* parent = nullptr);
};

/** Every command registered under @p parent (top-level ones for "")
 *  declared on @p app, in rank order. */
std::vector<Command> add_registered_commands(CLI::App& app, const std::string& parent = "");

}  // namespace arcmas::cli
