// The integrator of a run's plant: the solver the scenario names for a
// plant that is a set of ODEs (exactly Integrator::create: such a plant
// costs what it did before the ABI grew), wrapped to handle events for a
// plant that has them (plant/event_integrator.hpp), or the plant's own
// steps for one that steps itself (plant/self_stepping_integrator.hpp).
#pragma once

#include <memory>

#include "config/solver_config.hpp"
#include "plant/integrator.hpp"
#include "plant/plant_system.hpp"

namespace arcmas {

/** @p x0 is in and out: a plant's first event_update, at @p t0, may reset it. */
std::unique_ptr<Integrator> make_plant_integrator(const SolverConfig& config, PlantSystem& system, double t0,
                                                  double* x0);

}  // namespace arcmas
