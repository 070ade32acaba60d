// The solver factory: the method named in YAML picks the implementation.
#include "plant/integrator.hpp"

#include "base/errors.hpp"
#include "plant/rk4_integrator.hpp"
#include "plant/sundials_integrators.hpp"

namespace arcmas {

std::unique_ptr<Integrator> Integrator::create(const SolverConfig& config, OdeSystem& system,
                                               double t0, const double* x0) {
  if (config.method == "cvode_bdf") return make_cvode_bdf(config, system, t0, x0);
  if (config.method == "arkode_erk") return make_arkode_erk(config, system, t0, x0);
  if (config.method == "arkode_erk_fixed") return make_arkode_erk_fixed(config, system, t0, x0);
  if (config.method == "rk4") return std::make_unique<Rk4Integrator>(config, system, t0, x0);
  throw ConfigError("solver.method: unknown '" + config.method +
                    "'; expected arkode_erk, arkode_erk_fixed, cvode_bdf or rk4");
}

}  // namespace arcmas
