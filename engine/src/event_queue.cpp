#include "event_queue.hpp"

namespace arcmas {

void EventQueue::insert(Event e) {
  e.seq = next_seq_++;
  heap_.push(e);
}

void EventQueue::push(SimTime t, Phase phase, int order, int kind, int target) {
  Event e;
  e.t_us = t;
  e.phase = phase;
  e.order = order;
  e.kind = kind;
  e.target = target;
  insert(e);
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
  insert(e);
}

Event EventQueue::pop() {
  Event e = heap_.top();
  heap_.pop();
  if (e.period > 0) {
    Event next = e;
    next.k = e.k + 1;
    next.t_us = e.origin + next.k * e.period;
    insert(next);
  }
  return e;
}

}  // namespace arcmas
