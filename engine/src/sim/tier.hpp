// One tier of a run (disturbances, measurement, operator polls, arbitration,
// recording, ...): it puts its events into the queue and handles them.
// Adding a tier is adding a Tier, not editing the run loop.
#pragma once

#include "arcmas/time.hpp"
#include "sim/event_queue.hpp"

namespace arcmas {

class Tier {
 public:
  virtual ~Tier() = default;
  /** Schedule this tier's events for [start, end); every event carries
   *  @p kind, the tier's id in the run loop. */
  virtual void schedule(EventQueue& queue, int kind, SimTime start, SimTime end) = 0;
  /** Handle @p event (already popped) at its time. A tier may pop further
   *  events of its own that are due at the same instant (to batch them). */
  virtual void handle(const Event& event, EventQueue& queue) = 0;
  /** Whether handling may take noticeable wall time (LLM calls): the run
   *  loop then looks at its stop flag right after the instant. */
  virtual bool may_block() const { return false; }
};

}  // namespace arcmas
