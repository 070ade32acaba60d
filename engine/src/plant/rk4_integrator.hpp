// The classical fixed-step Runge-Kutta method of order 4 (four right-hand
// sides a step), for small plants that are not stiff at the step. It keeps
// nothing between steps but the state, so a restart after an input change
// only sets the time; it allocates nothing after construction.
#pragma once

#include <vector>

#include "plant/integrator.hpp"

namespace arcmas {

class Rk4Integrator final : public Integrator {
 public:
  /** c.step_s > 0: the longest step taken. */
  Rk4Integrator(const SolverConfig& c, OdeSystem& system, double t0, const double* x0);
  void reinit(double t, const double* x) override;
  void advance(double t_out, double* x) override;
  SolverStats stats() const override { return {4 * steps_, 0, steps_}; }

 private:
  void step(double h);

  OdeSystem& system_;
  double h_max_;
  double t_;
  long steps_{0};
  std::vector<double> y_, k1_, k2_, k3_, k4_, tmp_;
};

}  // namespace arcmas
