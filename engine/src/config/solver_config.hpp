// The solver settings of a run (the `solver` key), which config parses and
// the plant's integrators read.
#pragma once

#include <string>

#include "arcmas/time.hpp"

namespace arcmas {

// read_run_config fills this from the run document; the defaults are the
// run schema's ("solver" in schemas/scenario.schema.json), written nowhere else.
struct SolverConfig {
  std::string method;  // cvode_bdf, arkode_erk, arkode_erk_fixed or rk4 (plant/integrator.hpp)
  double rtol{0};      // the adaptive methods only
  double atol{0};
  double max_step_s{0.0};      // 0: no limit; the engine sets one control period
  double initial_step_s{0.0};  // 0: let the solver estimate it
  // The fixed-step methods only: the step, which divides the sample period.
  // A segment between two events shorter than a step (an off-grid
  // breakpoint) is crossed in equal steps no longer than this one.
  double step_s{0.0};
  std::string tableau;  // arkode_erk_fixed: an ARKODE ERK table name, "" for its order-4 default
  // A plant that steps itself (plant.communication_step): the span of its
  // steps, which divides the sample period; the sample period when not given.
  SimTime communication_step{0};
  bool communication_step_given{false};
};

/** Whether @p method integrates with a fixed step (takes solver.step / substeps). */
bool is_fixed_step_method(const std::string& method);
/** Whether ARKODE knows the explicit Butcher table @p name (e.g. ARKODE_ZONNEVELD_5_3_4). */
bool erk_table_exists(const std::string& name);

}  // namespace arcmas
