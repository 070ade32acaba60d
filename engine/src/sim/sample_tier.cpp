#include "sim/sample_tier.hpp"

#include "plant/noise.hpp"

namespace arcmas {

SampleTier::SampleTier(Assembly& assembly, RunState& state) : a_(assembly), s_(state) {}

void SampleTier::schedule(EventQueue& queue, int kind, SimTime start, SimTime) {
  queue.push_periodic(start, a_.config.sample_period, Phase::kMeasurement, 0, kind, 0);
}

void SampleTier::handle(const Event& event, EventQueue&) {
  const SimTime t = event.t_us;
  const bool noisy = t >= 0;
  const std::uint64_t seed = a_.config.seed;
  for (std::size_t i = 0; i < a_.state_names.size(); ++i) {
    double y = s_.x[i];
    if (noisy && a_.noise_sigma[i] > 0) y += a_.noise_sigma[i] * gaussian(seed, a_.noise_key[i], t);
    s_.signals[i] = y;
  }
  a_.system->disturbances_at(to_seconds(t), d_scratch_);
  for (std::size_t j = 0; j < d_scratch_.size(); ++j) s_.signals[a_.first_disturbance_signal + j] = d_scratch_[j];
  for (std::size_t k = 0; k < a_.schedule_profiles.size(); ++k)
    s_.signals[a_.first_schedule_signal + k] = a_.schedule_profiles[k]->value(t);
  ++s_.samples;
}

}  // namespace arcmas
