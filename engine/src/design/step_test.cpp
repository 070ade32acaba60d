#include "design/step_test.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>

#include "plant/integrator.hpp"

namespace arcmas::design {

StepResponse run_step_test(PlantSystem& system, const SolverConfig& solver, const std::vector<double>& x0,
                           const std::vector<double>& u0, const StepTest& test) {
  if (x0.size() != system.size()) throw std::invalid_argument("step test: the state has the wrong size");
  if (test.mv >= u0.size()) throw std::invalid_argument("step test: no such MV");
  if (test.cv_state >= x0.size()) throw std::invalid_argument("step test: no such state");
  if (!(test.du != 0.0) || !std::isfinite(test.du)) throw std::invalid_argument("step test: the MV step is zero");
  if (!(test.duration_s > 0) || !(test.dt_s > 0) || !(test.dt_s <= test.duration_s))
    throw std::invalid_argument("step test: the window and the sampling interval must be > 0");

  StepResponse r;
  r.du = test.du;
  r.y0 = x0[test.cv_state];
  std::vector<double> u = u0;
  u[test.mv] += test.du;
  system.set_commands(u);
  std::vector<double> x = x0;
  auto integrator = Integrator::create(solver, system, 0.0, x.data());
  const auto samples = static_cast<std::size_t>(std::floor(test.duration_s / test.dt_s + 1e-9));
  r.t.reserve(samples + 1);
  r.y.reserve(samples + 1);
  r.t.push_back(0.0);
  r.y.push_back(x[test.cv_state]);
  for (std::size_t k = 1; k <= samples; ++k) {
    const double t = static_cast<double>(k) * test.dt_s;
    integrator->advance(t, x.data());
    r.t.push_back(t);
    r.y.push_back(x[test.cv_state]);
  }
  system.set_commands(u0);
  return r;
}

}  // namespace arcmas::design
