// Recording, on the sample grid from t = 0: the metrics see every sample;
// the trajectory gets a row every record_period. Both read the same row of
// column values, assembled once per instant.
#pragma once

#include <vector>

#include "output/recorder.hpp"
#include "sim/assembly.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"

namespace arcmas {

class RecordTier final : public Tier {
 public:
  /** @p recorder may be null: metrics only. */
  RecordTier(Assembly& assembly, RunState& state, Recorder* recorder);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;

 private:
  enum Target : int { kMetrics = 0, kRow = 1 };
  void update_columns(SimTime t);
  Assembly& a_;
  RunState& s_;
  Recorder* rec_;
  std::vector<double> values_;
  std::vector<int32_t> labels_;  // per row: the winners, then the conditioning stages
};

}  // namespace arcmas
