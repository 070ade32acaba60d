#include "plant/plant_integrator.hpp"

#include "plant/event_integrator.hpp"
#include "plant/self_stepping_integrator.hpp"

namespace arcmas {

std::unique_ptr<Integrator> make_plant_integrator(const SolverConfig& config, PlantSystem& system, double t0,
                                                  double* x0) {
  const PlantGrowth& g = system.growth();
  if (g.self_stepping) return std::make_unique<SelfSteppingIntegrator>(system, config.communication_step, t0);
  if (g.has_events()) return std::make_unique<EventIntegrator>(config, system, t0, x0);
  return Integrator::create(config, system, t0, x0);
}

}  // namespace arcmas
