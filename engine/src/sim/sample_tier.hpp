// The regulatory sample: every sample period, the measured states (true
// state plus counter-based noise from t = 0 on), the disturbances and the
// schedules become the signals the agents and the arbiter see.
#pragma once

#include "sim/assembly.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"

namespace arcmas {

class SampleTier final : public Tier {
 public:
  SampleTier(Assembly& assembly, RunState& state);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;

 private:
  Assembly& a_;
  RunState& s_;
  std::vector<double> d_scratch_;
};

}  // namespace arcmas
