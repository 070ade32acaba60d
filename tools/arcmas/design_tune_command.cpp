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

namespace arcmas::cli {

namespace {

struct TuneOptions {
  std::filesystem::path scenario;
  std::vector<std::string> at, pairs;
  std::optional<double> delta;
  std::string rule{"paper"};
  double max_window_h{48.0};
  bool json{false};
};

ExitCode tune(const TuneOptions& o) {
  design::TuneRequest req;
  req.scenario = o.scenario;
  req.delta = o.delta;
  try {
    for (const auto& a : o.at) req.at.push_back(design::HeldValue::parse(a));
    for (const auto& p : o.pairs) req.pairs.push_back(design::PairRequest::parse(p));
    req.rule = design::TauCRule::parse(o.rule);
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
  cmd->add_option("--at", o->at,
                  "Hold an MV or a disturbance at a value, NAME=VALUE (repeatable); the states are solved for the "
                  "steady state the steps start from. Without --at: the scenario's initial state")
      ->expected(1)
      ->take_all();
  cmd->add_option("--pair", o->pairs, "A loop MV:CV to step-test (repeatable, at least one)")
      ->expected(1)
      ->take_all()
      ->required();
  cmd->add_option("--delta", o->delta, "The step, in the MV's unit, taken up and down (default: 1 % of its range, small enough for a linear fit)");
  cmd->add_option("--tau-c", o->rule,
                  "Closed-loop time constant: 'paper' (tau_c + theta = 0.6 tau, the default), 'skogestad' "
                  "(tau_c = theta) or a duration such as '120 s'");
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
