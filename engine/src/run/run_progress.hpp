// The progress line of one long run: simulated time so far, its share of
// the whole, and the ETA of the whole run, warm-up included.
#pragma once

#include "arcmas/time.hpp"
#include "sim/simulation.hpp"

namespace arcmas {

/** A progress callback for Simulation::run that logs at info level, or an
 *  empty one when info messages are not shown. */
ProgressFn run_progress(SimTime warmup);

}  // namespace arcmas
