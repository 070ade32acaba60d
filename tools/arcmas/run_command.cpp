// arcmas run SCENARIO ARCHITECTURE: one experiment into a run directory,
// then its metrics as a table on stdout.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"

namespace arcmas::cli {

namespace {

struct RunOptions {
  RunRequest request;
  std::string out;
  std::uint64_t seed{0};
  CLI::Option* seed_option{nullptr};
};

void print_metrics(const nlohmann::json& metrics) {
  std::size_t width = 6;
  for (const auto& [k, _] : metrics.items()) width = std::max(width, k.size());
  fmt::print("{:<{}}  {:>14}\n", "metric", width, "value");
  fmt::print("{:-<{}}  {:->14}\n", "", width, "");
  for (const auto& [k, v] : metrics.items()) {
    const double x = v.get<double>();
    fmt::print("{:<{}}  {:>14.6g}\n", k, width, x);
  }
}

ExitCode run(RunOptions& o) {
  RunRequest req = o.request;
  if (!o.out.empty()) req.out = o.out;
  if (*o.seed_option) req.seed = o.seed;
  // Shown or not by the log level (-q hides it).
  req.progress = true;
  const RunOutcome r = run_experiment(req);
  if (r.status != RunStatus::complete) {
    fmt::print(stderr, "error: {}\n", r.error);
    if (!r.dir.empty()) fmt::print(stderr, "run directory (failed): {}\n", r.dir.string());
    return exit_code(r.status);
  }
  print_metrics(r.metrics);
  fmt::print("run directory: {}\n", r.dir.string());
  return kComplete;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run", "Run a scenario with an architecture into a run directory");
  cmd->add_option("scenario", o->request.scenario, "Scenario YAML (plant, disturbances, metrics)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("architecture", o->request.architecture,
                  "Architecture YAML (agents, orchestrator or controller)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", o->out, "Run directory (default runs/<scenario>-<architecture>-<seed>)");
  cmd->add_option("--set", o->request.overrides,
                  "Override a key of the merged document, e.g. --set duration=6000 (repeatable)")
      ->take_last()
      ->allow_extra_args(false)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->seed_option = cmd->add_option("--seed", o->seed, "Noise seed (overrides the scenario's)");
  cmd->add_flag("--force", o->request.force, "Replace an existing run directory");
  return Command{cmd, [o] { return run(*o); }};
}

}  // namespace arcmas::cli
