#include "sim/record_tier.hpp"

#include <algorithm>

namespace arcmas {

RecordTier::RecordTier(Assembly& assembly, RunState& state, Recorder* recorder)
    : a_(assembly),
      s_(state),
      rec_(recorder),
      values_(assembly.columns.names.size(), 0.0),
      labels_(2 * assembly.input_names.size(), -1) {}

void RecordTier::schedule(EventQueue& queue, int kind, SimTime, SimTime) {
  queue.push_periodic(0, a_.config.sample_period, Phase::kRecord, 0, kind, kMetrics);
  if (rec_) queue.push_periodic(0, a_.config.record_period, Phase::kRecord, 1, kind, kRow);
}

void RecordTier::update_columns(SimTime t) {
  const ColumnLayout& c = a_.columns;
  double* v = values_.data();
  v[0] = to_seconds(t);
  const std::size_t n = a_.state_names.size();
  for (std::size_t i = 0; i < n; ++i) {
    v[c.states + i] = s_.x[i];
    v[c.measured + i] = s_.signals[i];
  }
  const auto& cmd = a_.system->commands();
  for (std::size_t i = 0; i < cmd.size(); ++i) v[c.commands + i] = cmd[i];
  for (std::size_t k = 0; k < c.lagged_inputs.size(); ++k)
    v[c.lagged + k] = s_.x[static_cast<std::size_t>(a_.system->lag_index(c.lagged_inputs[k]))];
  for (std::size_t j = 0; j < a_.disturbance_names.size(); ++j)
    v[c.disturbances + j] = s_.signals[a_.first_disturbance_signal + j];
  for (std::size_t k = 0; k < a_.schedule_names.size(); ++k)
    v[c.schedules + k] = s_.signals[a_.first_schedule_signal + k];
}

void RecordTier::handle(const Event& event, EventQueue&) {
  if (event.target == kMetrics) {
    update_columns(event.t_us);
    SampleView view{event.t_us, to_seconds(a_.config.sample_period), values_.data(), s_.winners.data(),
                    s_.conditioned.data(), s_.modes.data()};
    a_.metrics->sample(view);
    return;
  }
  // The metrics event ran at this instant already (same grid, earlier order).
  // The winner columns, then the conditioning-stage columns.
  std::copy(s_.winners.begin(), s_.winners.end(), labels_.begin());
  std::copy(s_.conditioned.begin(), s_.conditioned.end(), labels_.begin() + static_cast<std::ptrdiff_t>(s_.winners.size()));
  rec_->trajectory_row(values_.data(), labels_.data());
}

}  // namespace arcmas
