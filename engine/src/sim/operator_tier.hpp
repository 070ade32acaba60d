// Operator polls: each agent proposes at its own period; its proposal is
// held until its next poll. Agents that may run concurrently and are due at
// the same instant are polled together on the worker pool, inside one LLM
// window (one deadline); their results land in declaration order.
#pragma once

#include "sim/assembly.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"

namespace arcmas {

class OperatorTier final : public Tier {
 public:
  OperatorTier(Assembly& assembly, RunState& state) : a_(assembly), s_(state) {}
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;
  /** Only agents that can reach an LLM take noticeable wall time. */
  bool may_block() const override { return !a_.router->empty(); }

 private:
  void poll(SimTime t, std::size_t agent);
  Assembly& a_;
  RunState& s_;
  int kind_{-1};
};

}  // namespace arcmas
