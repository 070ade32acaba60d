// The regulatory sample: every sample period, the measured states and
// outputs (true value plus counter-based noise from t = 0 on), the
// disturbances and the schedules become the signals the agents and the
// arbiter see. A plant's outputs are computed here, from the states at the
// sample, and kept noise-free in RunState::outputs for the record.
#pragma once

#include <cstdint>
#include <vector>

#include "plant/plant_system.hpp"
#include "plant/profile.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"

namespace arcmas {

/** What the sample tier reads. The signals are laid out as the run's:
 *  measured states from 0, then the measured outputs, then the
 *  disturbances, then the schedules. */
struct SampleSources {
  SimTime period{0};
  std::uint64_t seed{0};
  std::vector<double> noise_sigma;       // per measured signal (states, then outputs)
  std::vector<std::uint64_t> noise_key;  // per measured signal
  PlantSystem* system{nullptr};          // the disturbances' values, the outputs
  std::size_t n_outputs{0};              // the last n_outputs measured signals are outputs
  std::size_t first_disturbance{0}, first_schedule{0};
  std::vector<const Profile*> schedules;
};

class SampleTier final : public Tier {
 public:
  SampleTier(SampleSources sources, RunState& state);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;

 private:
  SampleSources in_;
  RunState& s_;
  std::vector<double> d_scratch_;
};

std::unique_ptr<Tier> make_sample_tier(const TierSetting& setting);

}  // namespace arcmas
