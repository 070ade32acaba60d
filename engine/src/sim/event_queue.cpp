#include "sim/event_queue.hpp"

#include <limits>

namespace arcmas {

namespace {
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
}  // namespace

void EventQueue::push(SimTime t, Phase phase, int order, int kind, int target) {
  Event e;
  e.t_us = t;
  e.phase = phase;
  e.order = order;
  e.kind = kind;
  e.target = target;
  e.seq = next_seq_++;
  heap_.push(e);
}

void EventQueue::push_periodic(SimTime origin, SimTime period, Phase phase, int order, int kind,
                               int target) {
  Event e;
  e.t_us = origin;
  e.phase = phase;
  e.order = order;
  e.kind = kind;
  e.target = target;
  e.period = period;
  e.origin = origin;
  e.k = 0;
  e.seq = next_seq_++;
  periodic_.push_back(e);
  find_first_periodic();
}

void EventQueue::find_first_periodic() {
  std::size_t best = kNone;
  for (std::size_t i = 0; i < periodic_.size(); ++i)
    if (best == kNone || periodic_[i].key() < periodic_[best].key()) best = i;
  first_ = best;
}

SimTime EventQueue::next_time() const {
  const std::size_t p = first_periodic();
  if (p == kNone) return heap_.top().t_us;
  if (heap_.empty()) return periodic_[p].t_us;
  return std::min(heap_.top().t_us, periodic_[p].t_us);
}

const Event& EventQueue::peek() const {
  const std::size_t p = first_periodic();
  if (p == kNone || (!heap_.empty() && heap_.top().key() < periodic_[p].key())) return heap_.top();
  return periodic_[p];
}

Event EventQueue::pop() {
  const std::size_t p = first_periodic();
  if (p == kNone || (!heap_.empty() && heap_.top().key() < periodic_[p].key())) {
    Event e = heap_.top();
    heap_.pop();
    return e;
  }
  Event e = periodic_[p];
  // Re-arm at the next exact multiple; a new sequence number keeps the
  // insertion order meaningful among events armed at the same key.
  Event& next = periodic_[p];
  next.k = e.k + 1;
  next.t_us = e.origin + next.k * e.period;
  next.seq = next_seq_++;
  find_first_periodic();
  return e;
}

}  // namespace arcmas
