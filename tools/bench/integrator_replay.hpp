// The plant alone, integrated over the MVs a finished run applied: the same
// sample grid, the same breakpoints (Assembly::breakpoints, as the run
// collects them) and re-inits, none of the agents, noise, metrics or files.
// The baseline the benchmark divides a whole run by.
#pragma once

#include "plant/integrator.hpp"
#include "sim/simulation.hpp"

namespace arcmas::bench {

/** Replay @p sim's command history (keep_command_history(true) before its
 *  run); returns the solver stats of the replay. */
SolverStats replay_integrator_only(Simulation& sim);

}  // namespace arcmas::bench
