// One tier of a run (disturbances, measurement, operator polls, arbitration,
// recording, ...): it puts its events into the queue, handles them, and
// keeps what it counts and logs. Adding a tier is adding a Tier and its
// line in tier_list.cpp, not editing the run loop.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "arcmas/time.hpp"
#include "sim/event_queue.hpp"

namespace arcmas {

/** A name and a value a tier counted over a run; it reaches metrics.json. */
using TierCounter = std::pair<std::string, double>;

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
  /** What the tier counted so far, in a fixed order of its own. The run
   *  merges every tier's counters, in the order of the tier list. */
  virtual std::vector<TierCounter> counters() const { return {}; }
};

}  // namespace arcmas
