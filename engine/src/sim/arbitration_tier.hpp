// Arbitration: the orchestrator combines the held proposals into the MVs
// (or a controller sets them itself, and the host conditions them as the
// architecture says); the MVs go to the actuators, and
// each agent polled since the last arbitration learns the value applied to
// its MV (for back-calculation). With a recorder, the tier keeps the logs of
// what it decides: the agents' and the orchestrator's lines, and a
// controller's own (run_log.hpp).
#pragma once

#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "sim/assembly.hpp"
#include "sim/command_history.hpp"
#include "sim/run_log.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"

namespace arcmas {

class ArbitrationTier final : public Tier {
 public:
  /** @p recorder (no logs without one) and @p history may be null. */
  ArbitrationTier(Assembly& assembly, RunState& state, Recorder* recorder, CommandHistory* history);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;
  /** Only a controller of a run with LLM backends may wait on one. */
  bool may_block() const override { return calls_llm_; }

 private:
  void arbitrate(SimTime t);
  Assembly& a_;
  RunState& s_;
  std::unique_ptr<RunLog> log_;
  CommandHistory* history_;
  CommandConditioning conditioning_;  // a controller's, with its own last values
  const bool calls_llm_;  // fixed by the assembly: read once, not at every arbitration
};

std::unique_ptr<Tier> make_arbitration_tier(const TierSetting& setting);

}  // namespace arcmas
