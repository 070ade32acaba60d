// arcmas design analyse: a scenario's plant linearised at an operating
// point, its gains, interaction, poles and zeros, and the chosen pairs'
// first-order models and SIMC settings (design/plant_analysis.hpp).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "design/plant_analysis.hpp"
#include "design_options.hpp"

namespace arcmas::cli {

namespace {

struct AnalyseOptions {
  std::filesystem::path scenario;
  PointOptions point;
  std::vector<std::string> cvs;
  bool no_lags{false};
  bool finite_differences{false};
  std::optional<std::filesystem::path> out;
  bool force{false};
  bool json{false};
};

ExitCode analyse(const AnalyseOptions& o) {
  design::AnalysisRequest req;
  req.scenario = o.scenario;
  req.cvs = o.cvs;
  req.lags = !o.no_lags;
  req.finite_differences = o.finite_differences;
  try {
    auto read = o.point.read();
    req.at = std::move(read.at);
    req.pairs = std::move(read.pairs);
    req.rule = read.rule;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  }
  return run_reporting_errors([&] {
    const design::PlantAnalysis analysis = design::analyse_plant(req);
    if (o.out) design::write_analysis(analysis, *o.out, o.force);
    if (o.json)
      fmt::print("{}\n", analysis.to_json().dump(2));
    else
      fmt::print("{}\n", analysis.to_markdown());
    if (o.out) fmt::print(stderr, "analysis written to {}\n", (*o.out / "analysis.md").string());
    return kComplete;
  });
}

Command add_design_analyse_command(CLI::App& design) {
  auto o = std::make_shared<AnalyseOptions>();
  auto* cmd = design.add_subcommand(
      "analyse", "Linearise a scenario's plant at an operating point: G(0), RGA, poles, zeros, pair models and SIMC");
  cmd->add_option("scenario", o->scenario, "Scenario YAML whose plant is analysed")->required()->check(CLI::ExistingFile);
  add_at_option(cmd, o->point);
  add_pair_option(cmd, o->point,
                  "A loop MV:CV to model (Kp, tau, theta) and tune by SIMC (repeatable); a one-to-one pairing also "
                  "gets its Niederlinski index");
  cmd->add_option("--cv", o->cvs,
                  "A state to take as an output (repeatable); default: the pairs' CVs, or every state without --pair")
      ->expected(1)
      ->take_all();
  cmd->add_flag("--no-lags", o->no_lags,
                "Leave the scenario's actuator lags out of the state-space model and its poles (theta stays the lag)");
  cmd->add_flag("--finite-differences", o->finite_differences,
                "Linearise by central finite differences even where the plant has an analytic Jacobian");
  add_tau_c_option(cmd, o->point.tau_c);
  cmd->add_option("--out,-o", o->out, "Also write analysis.json and analysis.md into this directory");
  cmd->add_flag("--force", o->force, "Replace an earlier analysis in --out (never other files)");
  cmd->add_flag("--json", o->json, "Print the analysis as JSON instead of text");
  cmd->footer(
      "tau is the time a pair's step response on the plant without actuator lags first reaches 63.2 % of its final "
      "change; theta is the MV's actuator lag. Exit codes: 0 done, 2 bad input or a result that cannot be had "
      "(a singular G(0), a step that never settles).");
  return Command{cmd, [o] { return analyse(*o); }};
}

}  // namespace

const CommandRegistration kDesignAnalyseCommand{5, add_design_analyse_command, "design"};

}  // namespace arcmas::cli
