#include "sim/sample_tier.hpp"

#include "plant/noise.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

SampleTier::SampleTier(SampleSources sources, RunState& state) : in_(std::move(sources)), s_(state) {}

void SampleTier::schedule(EventQueue& queue, int kind, SimTime start, SimTime) {
  queue.push_periodic(start, in_.period, Phase::kMeasurement, 0, kind, 0);
}

void SampleTier::handle(const Event& event, EventQueue&) {
  const SimTime t = event.t_us;
  const bool noisy = t >= 0;
  if (in_.n_outputs > 0) in_.system->outputs(to_seconds(t), s_.x.data(), s_.outputs.data());
  // The measured signals are the states, then the outputs.
  const std::size_t n_states = in_.noise_sigma.size() - in_.n_outputs;
  for (std::size_t i = 0; i < in_.noise_sigma.size(); ++i) {
    double y = i < n_states ? s_.x[i] : s_.outputs[i - n_states];
    if (noisy && in_.noise_sigma[i] > 0) y += in_.noise_sigma[i] * gaussian(in_.seed, in_.noise_key[i], t);
    s_.signals[i] = y;
  }
  in_.system->disturbances_at(to_seconds(t), d_scratch_);
  for (std::size_t j = 0; j < d_scratch_.size(); ++j) s_.signals[in_.first_disturbance + j] = d_scratch_[j];
  for (std::size_t k = 0; k < in_.schedules.size(); ++k)
    s_.signals[in_.first_schedule + k] = in_.schedules[k]->value(t);
  ++s_.samples;
}

std::unique_ptr<Tier> make_sample_tier(const TierSetting& s) {
  const Assembly& a = s.assembly;
  SampleSources in;
  in.period = a.config.sample_period;
  in.seed = a.config.seed;
  in.noise_sigma = a.noise_sigma;
  in.noise_key = a.noise_key;
  in.system = a.system.get();
  in.n_outputs = a.output_names.size();
  in.first_disturbance = a.first_disturbance_signal;
  in.first_schedule = a.first_schedule_signal;
  for (const auto& p : a.schedule_profiles) in.schedules.push_back(p.get());
  return std::make_unique<SampleTier>(std::move(in), s.state);
}

}  // namespace arcmas
