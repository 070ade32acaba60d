#include "run/solver_check.hpp"

#include <cmath>

#include "base/errors.hpp"
#include "config/run_config.hpp"
#include "plugin/plugin_loader.hpp"
#include "run/experiment.hpp"
#include "sim/plant_replay.hpp"
#include "sim/simulation.hpp"

namespace arcmas {

namespace {

// The states at every sample from t = 0, row-major.
struct SampledStates {
  std::vector<double> t, x;
};

SampledStates replay(Simulation& sim, const SolverConfig& solver, SolverStats& stats) {
  SampledStates out;
  const std::size_t n = sim.assembly().system->size();
  stats = replay_plant(sim, solver, [&](SimTime t, const double* x) {
    if (t < 0) return;
    out.t.push_back(to_seconds(t));
    out.x.insert(out.x.end(), x, x + n);
  });
  return out;
}

}  // namespace

SolverCheck check_solver(const SolverCheckRequest& q) {
  if (!(q.reference_rtol > 0) || !(q.reference_atol > 0)) throw ConfigError("the reference tolerances must be > 0");
  Document doc = build_run_document(q.scenario, q.architecture, q.overrides, q.seed);
  const RunConfig config = read_run_config(doc);
  PluginLoader loader;
  Simulation sim(doc, config, loader);
  sim.keep_command_history(true);
  SolverCheck out;
  out.samples = sim.run(nullptr).samples;

  out.solver = config.solver;
  out.reference = config.solver;
  out.reference.method = "arkode_erk";
  out.reference.rtol = q.reference_rtol;
  out.reference.atol = q.reference_atol;
  out.reference.initial_step_s = 0;
  out.reference.step_s = 0;
  out.reference.tableau.clear();
  const SampledStates run = replay(sim, out.solver, out.solver_stats);
  const SampledStates ref = replay(sim, out.reference, out.reference_stats);

  // Names in state-vector order: the plant's states, then the lag states.
  const Assembly& a = sim.assembly();
  const std::size_t n = a.system->size();
  std::vector<std::string> names(n);
  for (std::size_t i = 0; i < a.state_names.size(); ++i) names[i] = a.state_names[i];
  for (std::size_t k = 0; k < a.columns.lagged_inputs.size(); ++k)
    names[static_cast<std::size_t>(a.system->lag_index(a.columns.lagged_inputs[k]))] =
        a.columns.names[a.columns.lagged + k];
  for (std::size_t k = 0; k < n; ++k) {
    StateDeviation d{names[k], 0.0, run.t.empty() ? 0.0 : run.t.front()};
    for (std::size_t row = 0; row < run.t.size(); ++row) {
      const double e = std::fabs(run.x[row * n + k] - ref.x[row * n + k]);
      if (e > d.largest || std::isnan(e)) {
        d.largest = e;
        d.at_s = run.t[row];
      }
    }
    out.states.push_back(d);
  }
  return out;
}

}  // namespace arcmas
