// arcmas run SCENARIO ARCHITECTURE: one experiment into a run directory,
// then its metrics as a table on stdout.
#include <algorithm>
#include <charconv>
#include <limits>
#include <optional>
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
  std::string seed;
  CLI::Option* seed_option{nullptr};
};

// Read by hand, not by CLI11: its conversion wraps -1 to 2^64 - 1 and
// reports every bad seed as that number.
std::optional<std::string> seed_problem(const std::string& text, std::uint64_t& seed) {
  // The schema's integers are signed 64-bit.
  constexpr auto kLargest = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::string expected = fmt::format("; expected an integer from 0 to {}", kLargest);
  if (text.empty()) return "the seed is empty" + expected;
  const auto shown = text.size() > 40 ? text.substr(0, 40) + "..." : text;
  if (text[0] == '-' && text.size() > 1 &&
      std::all_of(text.begin() + 1, text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return "the seed " + shown + " is negative" + expected;
  if (!std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return "'" + shown + "' is not a whole number" + expected;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), seed);
  if (ec == std::errc::result_out_of_range || end != text.data() + text.size() || seed > kLargest)
    return "the seed " + shown + " (" + std::to_string(text.size()) + " digits) is larger than " +
           std::to_string(kLargest) + expected;
  return std::nullopt;
}

void print_metrics(const nlohmann::json& metrics) {
  std::size_t width = 6;
  for (const auto& [k, _] : metrics.items()) width = std::max(width, k.size());
  fmt::print("{:<{}}  {:>14}\n", "metric", width, "value");
  fmt::print("{:-<{}}  {:->14}\n", "", width, "");
  for (const auto& [k, v] : metrics.items()) {
    // A metric the run could not define (an overshoot without a step, a
    // response that never settled) is null in metrics.json.
    if (v.is_number())
      fmt::print("{:<{}}  {:>14.6g}\n", k, width, v.get<double>());
    else
      fmt::print("{:<{}}  {:>14}\n", k, width, "undefined");
  }
}

ExitCode run(RunOptions& o) {
  RunRequest req = o.request;
  if (!o.out.empty()) req.out = o.out;
  if (*o.seed_option) {
    std::uint64_t seed = 0;
    if (auto problem = seed_problem(o.seed, seed)) {
      fmt::print(stderr, "error: --seed: {}\n", *problem);
      return kBadInput;
    }
    req.seed = seed;
  }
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
  o->seed_option = cmd->add_option("--seed", o->seed,
                                   "Seed of the measurement noise and of every seeded draw of a plugin, such as the "
                                   "emulated backend's faults (overrides the scenario's)");
  cmd->add_flag("--force", o->request.force, "Replace an existing run directory");
  return Command{cmd, [o] { return run(*o); }};
}

const CommandRegistration kRunCommand{10, add_run_command};

}  // namespace arcmas::cli
