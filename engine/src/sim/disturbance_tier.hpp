// Disturbance and schedule breakpoints: piecewise-constant profiles change
// value, so the plant's inputs are re-read and the integrator restarts.
#pragma once

#include <vector>

#include "plant/plant_system.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"

namespace arcmas {

class DisturbanceTier final : public Tier {
 public:
  /** @p breakpoints: the profiles' breakpoints over the run, sorted, unique. */
  DisturbanceTier(PlantSystem& system, std::vector<SimTime> breakpoints, RunState& state)
      : system_(system), breakpoints_(std::move(breakpoints)), s_(state) {}
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;

 private:
  PlantSystem& system_;
  std::vector<SimTime> breakpoints_;
  RunState& s_;
};

std::unique_ptr<Tier> make_disturbance_tier(const TierSetting& setting);

}  // namespace arcmas
