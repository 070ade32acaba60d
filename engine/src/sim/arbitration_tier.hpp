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

#include "llm/llm_router.hpp"
#include "plant/plant_system.hpp"
#include "plugin/plugin_instance.hpp"
#include "sim/agent_slot.hpp"
#include "sim/command_conditioning.hpp"
#include "sim/command_history.hpp"
#include "sim/mv_bounds.hpp"
#include "sim/run_log.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"

namespace arcmas {

/** What the arbitration tier reads and acts on, as the run holds it. */
struct ArbitrationParts {
  SimTime period{0};         // the arbiter's
  SimTime log_period{0};     // the orchestrator log's longest silence
  std::string arbiter_name;  // for its errors
  ArbiterInstance* arbiter{nullptr};
  LlmRouter* router{nullptr};  // a controller's calls get a window of their own; null: no LLM
  PlantSystem* system{nullptr};
  std::vector<AgentSlot>* agents{nullptr};
  std::vector<std::string> mvs;       // the plant's inputs
  std::vector<std::string> elements;  // what may win an MV, as the arbiter names them
  CommandConditioning conditioning;   // a controller's, at its t = 0 state; empty for an orchestrator
  /** Per MV (empty: none): the plant's range, which every command is
   *  clipped to before it reaches the plant, and the network's final clip. */
  std::vector<MvBounds> bounds;
  /** [mv][element] (empty: unknown): where each element's request is read,
   *  to tell a winner whose request equalled a bound (RunState::tied). */
  std::vector<std::vector<RequestSource>> sources;
};

class ArbitrationTier final : public Tier {
 public:
  /** @p recorder (no logs without one) and @p history may be null. */
  ArbitrationTier(ArbitrationParts parts, RunState& state, Recorder* recorder, CommandHistory* history);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;
  /** Only a controller of a run with LLM backends may wait on one. */
  bool may_block() const override { return calls_llm_; }
  /** mv_outside_range_<mv>, per MV with a declared range: the arbitrations
   *  whose command the host clipped to it. */
  std::vector<TierCounter> counters() const override;

 private:
  void arbitrate(SimTime t);
  /** Clip each command to its MV's declared range, counting and warning
   *  (once until the command is back inside). */
  void enforce_range(SimTime t);
  /** RunState::tied and at_bound of the commands about to be applied. */
  void mark_bounds();
  ArbitrationParts in_;
  RunState& s_;
  std::unique_ptr<RunLog> log_;
  CommandHistory* history_;
  const bool calls_llm_;  // fixed by the assembly: read once, not at every arbitration
  std::vector<long> outside_;     // per MV: commands clipped to the range
  std::vector<char> outside_now_;  // per MV: the last command was outside (warned)
};

std::unique_ptr<Tier> make_arbitration_tier(const TierSetting& setting);

}  // namespace arcmas
