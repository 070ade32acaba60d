// The JSON-line logs of agents and of the orchestrator: what is written and
// when (on a change of mode, of winning, of a winner, and at least every
// log_period); and a controller's own lines, at the steps it asks for.
// Only called when the run has a recorder.
#pragma once

#include <vector>

#include "output/recorder.hpp"
#include "output/json_line.hpp"
#include "sim/assembly.hpp"
#include "sim/run_state.hpp"

namespace arcmas {

class RunLog {
 public:
  RunLog(const Assembly& assembly, const RunState& state, Recorder& recorder);
  /** Agent @p i was polled and its MV arbitrated at @p t; @p won: its
   *  request is what the arbiter applied. */
  void agent(SimTime t, std::size_t i, bool won);
  /** The arbiter ran at @p t. */
  void orchestrator(SimTime t);
  /** The controller stepped at @p t and asks for a line (controller.jsonl). */
  void controller(SimTime t);

 private:
  struct AgentLog {
    int32_t mode{-2};
    bool won{false};
    SimTime last{-1};
  };
  const Assembly& a_;
  const RunState& s_;
  Recorder& rec_;
  std::vector<AgentLog> agents_;
  std::vector<int32_t> logged_winners_;
  SimTime orchestrator_last_{-1};
  JsonLine line_;  // reused for every line
};

}  // namespace arcmas
