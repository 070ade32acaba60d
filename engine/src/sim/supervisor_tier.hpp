// The supervisory tier: at t = 0, period, 2 period, ... (the scenario's
// supervisory_period) the engine builds a snapshot of what it holds, gives
// it to the supervisor, and passes the parameters it answers to the
// orchestrator's set_tunables, which bounds them. Between ticks it keeps the
// measured CVs and the winners of the last rate_window, sample by sample,
// for the rates and the winner switches of the snapshot.
//
// The snapshot (schemas/supervisor_snapshot.schema.json) holds the time; per
// measured CV its value and its rate (the least-squares slope of the
// measured samples of the last rate_window, per minute; 0 with fewer than
// two samples); per MV its last command, the element whose request reached
// it, that element's stage and selector in the orchestrator's network, and
// the winner switches within the window; the tunables in force; the regime
// of the last accepted answer; and the agents' table (name, CV, MV, held
// proposal, mode, selector, priority). It never holds an operator's
// rationale. Each tick is one line of supervisor.jsonl, which the tier
// declares to the recorder; its counts (supervisor_ticks, ...) reach
// metrics.json through counters().
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "output/recorder.hpp"
#include "llm/llm_router.hpp"
#include "plugin/plugin_instance.hpp"
#include "sim/agent_slot.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"

namespace arcmas {

/** What the tier counted over a run. */
struct SupervisorCounts {
  long ticks{0};
  long accepted{0};      // parameters the orchestrator took
  long rejected{0};      // malformed answers, or updates the orchestrator refused
  long fallthroughs{0};  // answers that kept the parameters in force ("keep")
};

/** What the supervisory tier reads and acts on, as the run holds it. The
 *  signals are laid out as the run's: the measured states from 0. */
struct SupervisorParts {
  SimTime sample_period{0};  // the window keeps every sample
  SimTime period{0};         // the supervisory period: a tick at each whole multiple from t = 0
  SimTime rate_window{0};    // the samples the rates and the winner switches look at
  SupervisorInstance* supervisor{nullptr};
  ArbiterInstance* arbiter{nullptr};  // an orchestrator with tunables
  LlmRouter* router{nullptr};         // the supervisor's calls get a window; null: no LLM
  std::vector<std::string> cvs;       // the measured states
  std::vector<std::string> cv_units;  // per measured state, "" when the plant gives none
  std::vector<std::string> mvs;       // the plant's inputs
  std::vector<std::string> elements;  // what may win an MV, as the arbiter names them
  std::vector<std::vector<StagePlace>> places;  // [mv][element]: its stage in that MV's network
  const std::vector<AgentSlot>* agents{nullptr};
};

class SupervisorTier final : public Tier {
 public:
  /** @p recorder may be null. */
  SupervisorTier(SupervisorParts parts, RunState& state, Recorder* recorder);
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;
  /** A supervisor of a run with LLM backends may wait on one. */
  bool may_block() const override { return calls_llm_; }
  /** supervisor_ticks, _accepted, _rejected and _fallthroughs. */
  std::vector<TierCounter> counters() const override;
  const SupervisorCounts& counts() const { return counts_; }

  /** The snapshot at @p t from what the tier and the state hold. */
  nlohmann::json snapshot(SimTime t) const;

 private:
  struct Sample {
    SimTime t;
    std::vector<double> cvs;       // measured states
    std::vector<int32_t> winners;  // per MV
  };
  void keep_sample(SimTime t);
  void tick(SimTime t);
  /** Apply @p answer_text; sets outcome and reason. */
  void apply(const std::string& answer_text, nlohmann::json& answer, std::string& outcome, std::string& reason);
  double rate_per_min(std::size_t cv) const;
  long winner_switches(std::size_t mv) const;

  SupervisorParts in_;
  RunState& s_;
  Recorder* rec_;
  SupervisorCounts counts_;
  const bool calls_llm_;
  std::deque<Sample> window_;
  nlohmann::json tunables_ = nlohmann::json::object();  // {name: value} in force
  std::optional<std::string> regime_;                   // of the last accepted answer
};

/** Null when the architecture has no supervisor. */
std::unique_ptr<Tier> make_supervisor_tier(const TierSetting& setting);

}  // namespace arcmas
