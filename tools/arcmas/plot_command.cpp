// arcmas plot RUN_DIR... [-o DIR] [--label NAME]...: the figures of existing
// run directories (the overlay the scenario's `figures:` declares, mode,
// selector-winner and supervisor rasters) and DIR/figures.json.
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "report/figures.hpp"

namespace arcmas::cli {

namespace {

struct PlotOptions {
  std::vector<std::string> runs;
  std::string out;
  std::vector<std::string> labels;
};

ExitCode plot(const PlotOptions& o) {
  PlotRequest request;
  for (const auto& r : o.runs) request.runs.emplace_back(r);
  request.out = !o.out.empty() ? std::filesystem::path(o.out)
                               : (request.runs.empty() ? std::filesystem::path("figures")
                                                       : request.runs.front() / "figures");
  request.labels = o.labels;
  const PlotOutcome r = plot_runs(request);
  if (!r.error.empty()) fmt::print(stderr, "error: {}\n", r.error);
  if (r.status == RunStatus::complete) fmt::print("figures: {}\n", (request.out / "figures.json").string());
  return exit_code(r.status);
}

}  // namespace

Command add_plot_command(CLI::App& app) {
  auto o = std::make_shared<PlotOptions>();
  auto* cmd = app.add_subcommand("plot", "Draw the figures of existing run directories");
  cmd->description(
      "Draw the figures of existing run directories: the overlay declared by the scenario's figures: section "
      "(one line per run in each panel), a mode raster per multi-agent run, a selector-winner raster per MV and "
      "the supervisor's regime and parameters, as PNGs with an index in DIR/figures.json. Needs Python 3 with "
      "matplotlib (apt-get install python3-matplotlib); ARCMAS_PYTHON names another interpreter.");
  cmd->add_option("runs", o->runs, "Run directories written by arcmas run")->required();
  cmd->add_option("--out,-o", o->out, "Directory for the figures (default RUN_DIR/figures of the first run)");
  cmd->add_option("--label", o->labels,
                  "A run's name in the figures, one per run in order (default: its architecture)")
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  return Command{cmd, [o] { return plot(*o); }};
}

const CommandRegistration kPlotCommand{30, add_plot_command};

}  // namespace arcmas::cli
