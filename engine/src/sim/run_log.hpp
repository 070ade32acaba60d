// The JSON-line logs of agents and of the orchestrator: what is written and
// when (on a change of mode, of winning, of a winner, and at least every
// log_period); and a controller's own lines, at the steps it asks for.
// Only called when the run has a recorder.
#pragma once

#include <vector>

#include "output/recorder.hpp"
#include "output/json_line.hpp"
#include "sim/agent_slot.hpp"
#include "sim/run_state.hpp"

namespace arcmas {

class RunLog {
 public:
  /** @p agents, @p mvs (the plant's inputs), @p elements (what may win
   *  an MV) and @p arbiter as the run holds them; @p log_period: the
   *  orchestrator's longest silence. */
  RunLog(const std::vector<AgentSlot>& agents, const std::vector<std::string>& mvs,
         const std::vector<std::string>& elements, const ArbiterInstance& arbiter, SimTime log_period,
         const RunState& state, Recorder& recorder);
  /** Agent @p i was polled and its MV arbitrated at @p t; @p won: its
   *  request is what the arbiter applied. A won request that equalled a
   *  bound of the MV (RunState::tied) is written with "tied_with". */
  void agent(SimTime t, std::size_t i, bool won);
  /** The arbiter ran at @p t. */
  void orchestrator(SimTime t);
  /** The controller stepped at @p t and asks for a line (controller.jsonl). */
  void controller(SimTime t);

 private:
  struct AgentLog {
    int32_t mode{-2};
    bool won{false};
    int32_t tied{-1};
    SimTime last{-1};
  };
  const std::vector<AgentSlot>& agent_slots_;
  const std::vector<std::string>& mvs_;
  const std::vector<std::string>& elements_;
  const ArbiterInstance& arbiter_;
  SimTime log_period_;
  const RunState& s_;
  Recorder& rec_;
  std::vector<AgentLog> agents_;
  std::vector<int32_t> logged_winners_;
  std::vector<int32_t> logged_tied_;
  SimTime orchestrator_last_{-1};
  JsonLine line_;  // reused for every line
};

}  // namespace arcmas
