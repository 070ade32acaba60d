#include "sim/disturbance_tier.hpp"

namespace arcmas {

void DisturbanceTier::schedule(EventQueue& queue, int kind, SimTime, SimTime end) {
  for (SimTime b : a_.breakpoints(end)) queue.push(b, Phase::kDisturbance, 0, kind, 0);
}

void DisturbanceTier::handle(const Event& event, EventQueue&) {
  a_.system->refresh_disturbances(event.t_us);
  s_.reinit = true;
}

}  // namespace arcmas
