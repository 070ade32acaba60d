// The scheduler's queue: events ordered totally by (time, phase, declaration
// order, insertion sequence), never by heap accident or thread timing.
// Periodic events are re-armed at exact multiples of their period from
// their origin, so no rounding accumulates.
#pragma once

#include <cstdint>
#include <queue>
#include <tuple>
#include <vector>

#include "arcmas/time.hpp"

namespace arcmas {

/** The phases of one instant, in the order they run. */
enum class Phase : int {
  kDisturbance = 0,  // profile breakpoints and schedule changes
  kMeasurement = 1,  // sample tick: measurements (+ noise)
  kSupervisor = 2,
  kOperator = 3,
  kOrchestrator = 4,
  kActuation = 5,
  kRecord = 6,
};

struct Event {
  SimTime t_us{0};
  Phase phase{Phase::kDisturbance};
  int order{0};          // declaration order within the phase (agent index, ...)
  std::uint64_t seq{0};  // insertion sequence, the last tie-breaker
  int kind{0};           // what to do (the simulation's own code)
  int target{0};         // which element it concerns
  SimTime period{0};     // > 0: re-armed at origin + k * period
  SimTime origin{0};
  std::int64_t k{0};

  auto key() const { return std::tuple{t_us, static_cast<int>(phase), order, seq}; }
};

// Periodic sources are few (one per agent, plus the sample, arbitration and
// record ticks) and fire every instant, so they live in a small vector that
// is scanned; one-off events (profile breakpoints) live in a heap.
class EventQueue {
 public:
  /** Schedule a one-off event. */
  void push(SimTime t, Phase phase, int order, int kind, int target);
  /** Schedule origin, origin + period, ... (each re-armed when popped). */
  void push_periodic(SimTime origin, SimTime period, Phase phase, int order, int kind, int target);
  bool empty() const { return heap_.empty() && periodic_.empty(); }
  SimTime next_time() const;
  /** The first event, without removing it. */
  const Event& peek() const;
  /** Remove and return the first event; a periodic one is re-armed. */
  Event pop();

 private:
  struct Later {
    bool operator()(const Event& a, const Event& b) const { return a.key() > b.key(); }
  };
  /** Index of the first periodic source, or npos (kept in first_, found
   *  again only when a periodic source is added or re-armed). */
  std::size_t first_periodic() const { return first_; }
  void find_first_periodic();
  std::priority_queue<Event, std::vector<Event>, Later> heap_;
  std::vector<Event> periodic_;
  std::uint64_t next_seq_{0};
  std::size_t first_{static_cast<std::size_t>(-1)};
};

}  // namespace arcmas
