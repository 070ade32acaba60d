// Operator polls: each agent proposes at its own period; its proposal is
// held until its next poll. Agents that may run concurrently and are due at
// the same instant are polled together, inside one LLM window (one
// deadline): those whose poll may wait on I/O (AgentSlot::pooled) on the
// worker pool, in one batch, the others on this thread; their results land
// in declaration order.
#pragma once

#include <vector>

#include "llm/llm_router.hpp"
#include "sim/agent_slot.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "sim/tier_list.hpp"
#include "sim/worker_pool.hpp"

namespace arcmas {

class OperatorTier final : public Tier {
 public:
  /** @p pool may be null (every agent polled on this thread). */
  OperatorTier(std::vector<AgentSlot>& agents, LlmRouter& router, WorkerPool* pool, RunState& state)
      : agents_(agents), router_(router), pool_(pool), s_(state) {}
  void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) override;
  void handle(const Event& event, EventQueue& queue) override;
  /** Only agents that can reach an LLM take noticeable wall time. */
  bool may_block() const override { return !router_.empty(); }

 private:
  void poll(SimTime t, std::size_t agent);
  std::vector<AgentSlot>& agents_;
  LlmRouter& router_;
  WorkerPool* pool_;
  RunState& s_;
  int kind_{-1};
};

std::unique_ptr<Tier> make_operator_tier(const TierSetting& setting);

}  // namespace arcmas
