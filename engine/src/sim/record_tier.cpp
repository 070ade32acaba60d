#include "sim/record_tier.hpp"

#include <algorithm>

#include "sim/assembly.hpp"

namespace arcmas {

RecordTier::RecordTier(RecordSources sources, RunState& state, Recorder* recorder)
    : in_(std::move(sources)),
      s_(state),
      rec_(recorder),
      values_(in_.columns->names.size(), 0.0),
      labels_(2 * in_.mvs.size(), -1) {
  if (!rec_) return;
  std::vector<std::string> header = in_.columns->names;
  // Per MV: the element whose request reached it, then the conditioning
  // stage (clip, rate limit, ...) that changed the value, empty for none.
  for (const auto& mv : in_.mvs) header.push_back(mv + "_winner");
  for (const auto& mv : in_.mvs) header.push_back(mv + "_conditioned");
  rec_->begin_trajectory(header, 2 * in_.mvs.size(), in_.elements);
}

void RecordTier::schedule(EventQueue& queue, int kind, SimTime, SimTime) {
  queue.push_periodic(0, in_.sample_period, Phase::kRecord, 0, kind, kMetrics);
  if (rec_) queue.push_periodic(0, in_.record_period, Phase::kRecord, 1, kind, kRow);
}

void RecordTier::update_columns(SimTime t) {
  const ColumnLayout& c = *in_.columns;
  double* v = values_.data();
  v[0] = to_seconds(t);
  for (std::size_t i = 0; i < in_.n_states; ++i) {
    v[c.states + i] = s_.x[i];
    v[c.measured + i] = s_.signals[i];
  }
  // The outputs sit beside the states, true and measured (sample_tier.hpp).
  for (std::size_t k = 0; k < in_.n_outputs; ++k) {
    v[c.states + in_.n_states + k] = s_.outputs[k];
    v[c.measured + in_.n_states + k] = s_.signals[in_.n_states + k];
  }
  const auto& cmd = in_.system->commands();
  for (std::size_t i = 0; i < cmd.size(); ++i) v[c.commands + i] = cmd[i];
  for (std::size_t k = 0; k < c.lagged_inputs.size(); ++k)
    v[c.lagged + k] = s_.x[static_cast<std::size_t>(in_.system->lag_index(c.lagged_inputs[k]))];
  for (std::size_t j = 0; j < in_.n_disturbances; ++j) v[c.disturbances + j] = s_.signals[in_.first_disturbance + j];
  for (std::size_t k = 0; k < in_.n_schedules; ++k) v[c.schedules + k] = s_.signals[in_.first_schedule + k];
}

void RecordTier::handle(const Event& event, EventQueue&) {
  if (event.target == kMetrics) {
    update_columns(event.t_us);
    SampleView view{event.t_us, to_seconds(in_.sample_period), values_.data(), s_.winners.data(),
                    s_.conditioned.data(), s_.modes.data(), s_.at_bound.data()};
    in_.metrics->sample(view);
    return;
  }
  // The metrics event ran at this instant already (same grid, earlier order).
  // The winner columns, then the conditioning-stage columns.
  std::copy(s_.winners.begin(), s_.winners.end(), labels_.begin());
  std::copy(s_.conditioned.begin(), s_.conditioned.end(),
            labels_.begin() + static_cast<std::ptrdiff_t>(s_.winners.size()));
  rec_->trajectory_row(values_.data(), labels_.data());
}

std::unique_ptr<Tier> make_record_tier(const TierSetting& s) {
  Assembly& a = s.assembly;
  RecordSources in;
  in.sample_period = a.config.sample_period;
  in.record_period = a.config.record_period;
  in.columns = &a.columns;
  in.system = a.system.get();
  in.n_states = a.state_names.size();
  in.n_outputs = a.output_names.size();
  in.n_disturbances = a.disturbance_names.size();
  in.n_schedules = a.schedule_names.size();
  in.first_disturbance = a.first_disturbance_signal;
  in.first_schedule = a.first_schedule_signal;
  in.mvs = a.input_names;
  in.elements = a.elements;
  in.metrics = a.metrics.get();
  return std::make_unique<RecordTier>(std::move(in), s.state, s.recorder);
}

}  // namespace arcmas
