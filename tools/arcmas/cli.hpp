// What the arcmas subcommands share: the exit codes, and how a subcommand
// is declared (its options on the app) and then run.
#pragma once

#include <functional>
#include <string>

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

Command add_run_command(CLI::App& app);
Command add_compare_command(CLI::App& app);
Command add_validate_command(CLI::App& app);
Command add_plot_command(CLI::App& app);
Command add_sweep_command(CLI::App& app);
Command add_collect_command(CLI::App& app);
Command add_replay_command(CLI::App& app);
Command add_diff_command(CLI::App& app);
Command add_resume_command(CLI::App& app);
Command add_plugins_command(CLI::App& app);
Command add_describe_command(CLI::App& app);
Command add_check_solver_command(CLI::App& app);

}  // namespace arcmas::cli
