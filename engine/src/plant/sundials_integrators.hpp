// The SUNDIALS-backed methods (sundials_integrators.cpp); Integrator::create
// chooses among them.
#pragma once

#include <memory>

#include "plant/integrator.hpp"

namespace arcmas {

std::unique_ptr<Integrator> make_cvode_bdf(const SolverConfig& c, OdeSystem& system, double t0, const double* x0);
std::unique_ptr<Integrator> make_arkode_erk(const SolverConfig& c, OdeSystem& system, double t0, const double* x0);
/** ERKStep with c.step_s fixed, the table c.tableau and fused vector operations. */
std::unique_ptr<Integrator> make_arkode_erk_fixed(const SolverConfig& c, OdeSystem& system, double t0,
                                                  const double* x0);

}  // namespace arcmas
