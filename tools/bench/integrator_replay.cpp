#include "bench/integrator_replay.hpp"

#include <algorithm>

namespace arcmas::bench {

SolverStats replay_integrator_only(Simulation& sim) {
  Assembly& a = sim.assembly();
  const CommandHistory& history = sim.command_history();
  const SimTime start = -a.config.warmup, end = a.config.duration, dt = a.config.sample_period;
  std::vector<double> x = a.initial_state;
  a.system->set_commands(a.initial_commands);
  a.system->refresh_disturbances(start);
  auto integ = Integrator::create(a.config.solver, *a.system, to_seconds(start), x.data());
  const std::vector<SimTime> breaks = a.breakpoints(end);
  std::size_t bi = 0, hi = 0;
  for (SimTime t = start; t < end; t += dt) {
    bool reinit = false;
    while (bi < breaks.size() && breaks[bi] <= t) {
      if (breaks[bi] == t) {
        a.system->refresh_disturbances(t);
        reinit = true;
      }
      ++bi;
    }
    while (hi < history.size() && history[hi].first <= t) {
      if (history[hi].second != a.system->commands()) {
        a.system->set_commands(history[hi].second);
        reinit = true;
      }
      ++hi;
    }
    if (reinit) integ->reinit(to_seconds(t), x.data());
    integ->advance(to_seconds(std::min(t + dt, end)), x.data());
  }
  return integ->stats();
}

}  // namespace arcmas::bench
