// The "integrator" of a plant that steps itself (describe() "stepping":
// "self", abi.h do_step, e.g. a co-simulation FMU): the host never
// integrates its states; it asks the plant to go from t to t + h with the
// commands and disturbances held at their values at t, and reads the states
// after. The steps lie on a grid of the communication step (which divides
// the sample period, so every sample falls on it); an integration that
// ends off the grid (an off-grid disturbance breakpoint) ends with a
// shorter step, and the next one starts with a shorter step back onto it.
#pragma once

#include "arcmas/time.hpp"
#include "plant/integrator.hpp"
#include "plant/plant_system.hpp"

namespace arcmas {

class SelfSteppingIntegrator final : public Integrator {
 public:
  /** @p communication_step > 0, in engine microseconds. */
  SelfSteppingIntegrator(PlantSystem& system, SimTime communication_step, double t0);
  /** Only the time: the plant keeps its own state and the host's inputs
   *  reach it with the next step. */
  void reinit(double t, const double*) override { t_ = seconds_to_simtime(t); }
  void advance(double t_out, double* x) override;
  SolverStats stats() const override { return {0, 0, steps_}; }

 private:
  PlantSystem& system_;
  SimTime h_;
  SimTime t_;
  long steps_{0};
};

}  // namespace arcmas
