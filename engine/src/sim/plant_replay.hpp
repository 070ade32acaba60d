// The plant alone, integrated over the MVs a finished run applied: the same
// sample grid, the same breakpoints (Assembly::breakpoints, as the run
// collects them) and re-inits, none of the agents, noise, metrics or files.
// The benchmark divides a whole run by it; the solver check drives two
// solvers with the same inputs through it, so only their integration
// differs.
#pragma once

#include <functional>

#include "plant/integrator.hpp"
#include "sim/simulation.hpp"

namespace arcmas {

/** Called at every sample time @p t with the full state there (plant
 *  states, then actuator-lag states), before it is advanced. */
using SampleStateFn = std::function<void(SimTime t, const double* x)>;

/** Replay @p sim's command history (keep_command_history(true) before its
 *  run) with @p solver; returns the solver stats of the replay. */
SolverStats replay_plant(Simulation& sim, const SolverConfig& solver, const SampleStateFn& at_sample = {});

}  // namespace arcmas
