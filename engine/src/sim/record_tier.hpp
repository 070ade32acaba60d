// Recording, on the sample grid from t = 0: the metrics see every sample;
// the trajectory gets a row every record_period. Both read the same row of
// column values, assembled once per instant. The tier owns the trajectory:
// it declares its columns to the recorder.
#pragma once

#include <vector>

#include "output/recorder.hpp"
#include "plant/plant_system.hpp"
#include "sim/column_layout.hpp"
#include "sim/metrics.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"

namespace arcmas {

/** What the record tier reads and where it writes. The signals are laid
 *  out as the run's: measured states from 0, then the disturbances, then
 *  the schedules. */
struct RecordSources {
  SimTime sample_period{0}, record_period{0};
  const ColumnLayout* columns{nullptr};
  const PlantSystem* system{nullptr};  // the commands, and where the lags' states sit
  std::size_t n_states{0}, n_outputs{0}, n_disturbances{0}, n_schedules{0};
  std::size_t first_disturbance{0}, first_schedule{0};
  std::vector<std::string> mvs;       // the plant's inputs, for the winner columns
  std::vector<std::string> elements;  // what may win an MV, as the arbiter names them
  MetricSet* metrics{nullptr};
};

class RecordTier final : public Tier {
 public:
  /** @p recorder may be null: metrics only. */
  RecordTier(RecordSources sources, RunState& state, Recorder* recorder);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;

 private:
  enum Target : int { kMetrics = 0,
                      kRow = 1 };
  void update_columns(SimTime t);
  RecordSources in_;
  RunState& s_;
  Recorder* rec_;
  std::vector<double> values_;
  std::vector<int32_t> labels_;  // per row: the winners, then the conditioning stages
};

std::unique_ptr<Tier> make_record_tier(const TierSetting& setting);

}  // namespace arcmas
