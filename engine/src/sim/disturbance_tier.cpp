#include "sim/disturbance_tier.hpp"

#include "sim/assembly.hpp"

namespace arcmas {

void DisturbanceTier::schedule(EventQueue& queue, int kind, SimTime, SimTime end) {
  for (SimTime b : breakpoints_)
    if (b < end) queue.push(b, Phase::kDisturbance, 0, kind, 0);
}

void DisturbanceTier::handle(const Event& event, EventQueue&) {
  system_.refresh_disturbances(event.t_us);
  s_.reinit = true;
}

std::unique_ptr<Tier> make_disturbance_tier(const TierSetting& s) {
  Assembly& a = s.assembly;
  return std::make_unique<DisturbanceTier>(*a.system, a.breakpoints(a.config.duration), s.state);
}

}  // namespace arcmas
