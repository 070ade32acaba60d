// What `arcmas plot` does, as a function the CLI (and `compare`) call: check
// the run directories, find Python 3 with matplotlib and the plot script,
// run it. The figures themselves are drawn by tools/plot/arcmas_plot.py.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "run/experiment.hpp"

namespace arcmas {

struct PlotRequest {
  std::vector<std::filesystem::path> runs;  // run directories written by `arcmas run`
  std::filesystem::path out;                // where the PNGs and figures.json go
  std::vector<std::string> labels;          // one per run, or none (the manifests' architectures)
  std::vector<std::string> signals;         // one overlay panel each instead of the scenario's, or none
  std::string format{"png"};                // png, svg or pdf
  std::optional<double> from_s, to_s;       // the time window drawn [s], or the whole run
};

struct PlotOutcome {
  RunStatus status{RunStatus::complete};
  /** One line for the user; empty when the script has printed its own. */
  std::string error;
};

/** Draw the figures of @p request's runs. Never throws: bad input (a path
 *  that is no run directory, a run without trajectory.csv, labels that do
 *  not match the runs) is bad_input; Python, matplotlib or the script
 *  missing, or the script failing, is failed. */
PlotOutcome plot_runs(const PlotRequest& request);

/** The plot script: $ARCMAS_DATA_DIR/plot/arcmas_plot.py, else beside the
 *  executable (../share/arcmas/plot in the build and the install tree),
 *  else the source tree's, else the configured install prefix's. */
std::optional<std::filesystem::path> plot_script();

/** Why @p dir is not a run directory the figures can read, or nullopt. */
std::optional<std::string> run_directory_problem(const std::filesystem::path& dir);

}  // namespace arcmas
