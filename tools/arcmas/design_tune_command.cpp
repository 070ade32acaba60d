// arcmas design tune: step tests on chosen pairs of a scenario's plant, a
// first-order-plus-dead-time fit of each and SIMC settings (design/tune.hpp).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "design/tune.hpp"
#include "design_options.hpp"

namespace arcmas::cli {

namespace {

struct TuneOptions {
  std::filesystem::path scenario;
  PointOptions point;
  std::optional<double> delta;
  double max_window_h{48.0};
  bool json{false};
};

ExitCode tune(const TuneOptions& o) {
  design::TuneRequest req;
  req.scenario = o.scenario;
  req.delta = o.delta;
  try {
    auto read = o.point.read();
    req.at = std::move(read.at);
    req.pairs = std::move(read.pairs);
    req.rule = read.rule;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  }
  if (!(o.max_window_h > 0)) {
    fmt::print(stderr, "error: --max-window: expected a number of hours > 0\n");
    return kBadInput;
  }
  req.max_window_s = o.max_window_h * 3600.0;
  return run_reporting_errors([&] {
    const design::TuneResult result = design::tune_pairs(req);
    if (o.json)
      fmt::print("{}\n", result.to_json().dump(2));
    else
      fmt::print("{}", result.to_markdown());
    return kComplete;
  });
}

Command add_design_tune_command(CLI::App& design) {
  auto o = std::make_shared<TuneOptions>();
  auto* cmd = design.add_subcommand(
      "tune", "Step-test chosen MV:CV pairs of a scenario's plant, fit first-order-plus-dead-time models, SIMC settings");
  cmd->add_option("scenario", o->scenario, "Scenario YAML whose plant is tested")->required()->check(CLI::ExistingFile);
  add_at_option(cmd, o->point);
  add_pair_option(cmd, o->point, "A loop MV:CV to step-test (repeatable, at least one)")->required();
  cmd->add_option("--delta", o->delta, "The step, in the MV's unit, taken up and down (default: 1 % of its range, small enough for a linear fit)");
  add_tau_c_option(cmd, o->point.tau_c);
  cmd->add_option("--max-window", o->max_window_h,
                  "Longest step window in hours (default 48); a response not settled by then is an error");
  cmd->add_flag("--json", o->json, "Print JSON for tools instead of text");
  cmd->footer(
      "Each pair is stepped by +delta and -delta from the same steady state. The tuning comes from the steps on "
      "the plant without its actuator lags, theta taken as the MV's lag (the paper's convention); where the MV "
      "has a lag, the steps are repeated with it and their fitted figures are reported beside. "
      "Exit codes: 0 done, 2 bad input or no model.");
  return Command{cmd, [o] { return tune(*o); }};
}

}  // namespace

const CommandRegistration kDesignTuneCommand{30, add_design_tune_command, "design"};

}  // namespace arcmas::cli
