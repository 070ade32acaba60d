// Disturbance and schedule breakpoints: piecewise-constant profiles change
// value, so the plant's inputs are re-read and the integrator restarts.
#pragma once

#include "sim/assembly.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"

namespace arcmas {

class DisturbanceTier final : public Tier {
 public:
  DisturbanceTier(Assembly& assembly, RunState& state) : a_(assembly), s_(state) {}
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;

 private:
  Assembly& a_;
  RunState& s_;
};

}  // namespace arcmas
