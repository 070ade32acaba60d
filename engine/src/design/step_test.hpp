// A simulated open-loop step test: the plant (with or without its actuator
// lags) starts at a steady state, one MV steps by du at t = 0 while every
// other input and every disturbance stays where it was, and one state is
// sampled every dt until the window ends.
#pragma once

#include <cstddef>
#include <vector>

#include "config/solver_config.hpp"
#include "design/fopdt_fit.hpp"
#include "plant/plant_system.hpp"

namespace arcmas::design {

struct StepTest {
  std::size_t mv{0};        ///< the plant input that steps
  double du{0.0};           ///< its step [MV unit], nonzero
  std::size_t cv_state{0};  ///< the state sampled (an index into the system's state)
  double duration_s{0.0};   ///< the window after the step, > 0
  double dt_s{0.0};         ///< the sampling interval, > 0
};

/** Run @p test on @p system from state @p x0 under commands @p u0 (a
 *  steady state of the system: the caller solved it). The commands are set
 *  back to @p u0 afterwards. std::invalid_argument on a bad test; whatever
 *  the integrator throws on a plant that fails. */
StepResponse run_step_test(PlantSystem& system, const SolverConfig& solver, const std::vector<double>& x0,
                           const std::vector<double>& u0, const StepTest& test);

}  // namespace arcmas::design
