#include "sim/plant_replay.hpp"

#include <algorithm>

namespace arcmas {

SolverStats replay_plant(Simulation& sim, const SolverConfig& solver, const SampleStateFn& at_sample) {
  Assembly& a = sim.assembly();
  const CommandHistory& history = sim.command_history();
  const SimTime start = -a.config.warmup, end = a.config.duration, dt = a.config.sample_period;
  std::vector<double> x = a.initial_state;
  std::vector<double> commands = a.initial_commands;
  a.system->set_commands(commands);
  a.system->refresh_disturbances(start);
  auto integ = Integrator::create(solver, *a.system, to_seconds(start), x.data());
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
    while (hi < history.size() && history.time(hi) <= t) {
      const double* mv = history.values(hi);
      if (!std::equal(mv, mv + history.width(), a.system->commands().begin())) {
        commands.assign(mv, mv + history.width());
        a.system->set_commands(commands);
        reinit = true;
      }
      ++hi;
    }
    if (at_sample) at_sample(t, x.data());
    if (reinit) integ->reinit(to_seconds(t), x.data());
    integ->advance(to_seconds(std::min(t + dt, end)), x.data());
  }
  return integ->stats();
}

}  // namespace arcmas
