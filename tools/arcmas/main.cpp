// arcmas: run and check co-simulation experiments defined in YAML.
//   arcmas [-q|-v] run SCENARIO.yaml ARCHITECTURE.yaml [--out DIR] [--set k=v]... [--seed N] [--force]
//   arcmas [-q|-v] validate FILE...
// Exit codes: 0 complete, 1 run-time failure, 2 bad input.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "config/config_error.hpp"
#include "output/log.hpp"
#include "run/experiment.hpp"

namespace {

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"arcmas: deterministic co-simulation of selector-chain control with agent plugins"};
  app.require_subcommand(1);
  // Subcommands hand the options they do not know to the app, so -q and -v
  // may come before or after the subcommand.
  app.fallthrough();
  app.set_version_flag("--version", std::string("arcmas ") + ARCMAS_CLI_VERSION);
  bool quiet = false;
  bool verbose = false;
  auto* quiet_flag =
      app.add_flag("-q,--quiet", quiet, "Print warnings and errors only (no progress or information lines)");
  app.add_flag("-v,--verbose", verbose, "Print debug messages too")->excludes(quiet_flag);

  arcmas::RunRequest req;
  std::string out;
  std::uint64_t seed = 0;
  auto* run = app.add_subcommand("run", "Run a scenario with an architecture into a run directory");
  run->add_option("scenario", req.scenario, "Scenario YAML (plant, disturbances, metrics)")
      ->required()
      ->check(CLI::ExistingFile);
  run->add_option("architecture", req.architecture, "Architecture YAML (agents, orchestrator or controller)")
      ->required()
      ->check(CLI::ExistingFile);
  run->add_option("--out,-o", out, "Run directory (default runs/<scenario>-<architecture>-<seed>)");
  run->add_option("--set", req.overrides,
                  "Override a key of the merged document, e.g. --set duration=6000 (repeatable)")
      ->take_last()
      ->allow_extra_args(false)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  auto* seed_opt = run->add_option("--seed", seed, "Noise seed (overrides the scenario's)");
  run->add_flag("--force", req.force, "Replace an existing run directory");

  std::vector<std::string> files;
  auto* validate = app.add_subcommand("validate", "Check YAML files against the schemas without running");
  validate->add_option("files", files, "Scenario or architecture files")->required()->check(CLI::ExistingFile);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  arcmas::set_log_level(quiet     ? arcmas::LogLevel::warning
                        : verbose ? arcmas::LogLevel::debug
                                  : arcmas::LogLevel::info);

  if (*run) {
    if (!out.empty()) req.out = out;
    if (*seed_opt) req.seed = seed;
    req.progress = true;  // shown or not by the log level
    arcmas::RunOutcome r = arcmas::run_experiment(req);
    if (r.exit_code != 0) {
      fmt::print(stderr, "error: {}\n", r.error);
      if (!r.dir.empty()) fmt::print(stderr, "run directory (failed): {}\n", r.dir.string());
      return r.exit_code;
    }
    print_metrics(r.metrics);
    fmt::print("run directory: {}\n", r.dir.string());
    return 0;
  }
  if (*validate) {
    int bad = 0;
    for (const auto& f : files) {
      try {
        arcmas::validate_file(f);
        fmt::print("{}: ok\n", f);
      } catch (const arcmas::ConfigError& e) {
        fmt::print(stderr, "{}\n", e.what());
        ++bad;
      } catch (const std::exception& e) {
        fmt::print(stderr, "{}: {}\n", f, e.what());
        ++bad;
      }
    }
    return bad ? 2 : 0;
  }
  return 0;
}
