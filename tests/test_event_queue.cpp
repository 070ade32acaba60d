#include <catch2/catch.hpp>

#include <vector>

#include "sim/event_queue.hpp"

using namespace arcmas;

TEST_CASE("simultaneous events run by phase, then declaration order, then insertion") {
  EventQueue q;
  q.push(10, Phase::kRecord, 0, 6, 0);
  q.push(10, Phase::kOperator, 2, 3, 2);
  q.push(10, Phase::kOperator, 1, 3, 1);
  q.push(10, Phase::kDisturbance, 0, 0, 0);
  q.push(10, Phase::kOperator, 1, 3, 99);  // same key as an earlier one: inserted later, runs later
  q.push(5, Phase::kRecord, 0, 6, 0);
  std::vector<int> targets;
  std::vector<SimTime> times;
  while (!q.empty()) {
    auto e = q.pop();
    times.push_back(e.t_us);
    targets.push_back(e.kind * 100 + e.target);
  }
  CHECK(times == std::vector<SimTime>{5, 10, 10, 10, 10, 10});
  CHECK(targets == std::vector<int>{600, 0, 301, 399, 302, 600});
}

TEST_CASE("periodic events land on exact multiples of their period") {
  EventQueue q;
  q.push_periodic(-6'000'000, 2'000'000, Phase::kMeasurement, 0, 1, 0);
  SimTime last = 0;
  for (int i = 0; i < 1'000'000; ++i) last = q.pop().t_us;
  REQUIRE(last == -6'000'000 + 999'999LL * 2'000'000);
}

namespace {

// The queue's order worked out the plain way: scan every periodic source
// and the one-off events for the least (time, phase, order, sequence).
class ScanQueue {
 public:
  void push(SimTime t, Phase phase, int order, int kind, int target) {
    events_.push_back({t, phase, order, seq_++, kind, target, 0, 0, 0});
  }
  void push_periodic(SimTime origin, SimTime period, Phase phase, int order, int kind, int target) {
    events_.push_back({origin, phase, order, seq_++, kind, target, period, origin, 0});
  }
  Event pop() {
    std::size_t best = 0;
    for (std::size_t i = 1; i < events_.size(); ++i)
      if (events_[i].key() < events_[best].key()) best = i;
    Event e = events_[best];
    if (e.period > 0) {
      Event& next = events_[best];
      next.k = e.k + 1;
      next.t_us = e.origin + next.k * e.period;
      next.seq = seq_++;
    } else {
      events_.erase(events_.begin() + static_cast<std::ptrdiff_t>(best));
    }
    return e;
  }

 private:
  std::vector<Event> events_;
  std::uint64_t seq_{0};
};

}  // namespace

TEST_CASE("many periodic sources and one-off events pop in the order a full scan gives") {
  EventQueue q;
  ScanQueue ref;
  // Sources like a run's: sample, arbitration and record ticks on one grid,
  // agents on slower grids with their own origins, some in the same phase.
  struct Source {
    SimTime origin, period;
    Phase phase;
    int order;
  };
  const std::vector<Source> sources{
      {-6, 2, Phase::kMeasurement, 0}, {-6, 2, Phase::kOrchestrator, 0}, {0, 2, Phase::kRecord, 0}, {0, 10, Phase::kRecord, 1}, {-6, 300, Phase::kOperator, 0}, {-6, 300, Phase::kOperator, 1}, {-4, 60, Phase::kOperator, 2}, {0, 600, Phase::kSupervisor, 0}, {-6, 7, Phase::kOperator, 3}, {3, 3, Phase::kMeasurement, 1}, {-6, 300, Phase::kOperator, 0}, {0, 4, Phase::kRecord, 0}};
  for (std::size_t k = 0; k < sources.size(); ++k) {
    const Source& s = sources[k];
    q.push_periodic(s.origin, s.period, s.phase, s.order, static_cast<int>(k), 0);
    ref.push_periodic(s.origin, s.period, s.phase, s.order, static_cast<int>(k), 0);
  }
  int compared = 0;
  for (int i = 0; i < 20000; ++i) {
    if (i % 7 == 0) {
      // A one-off event ahead of the queue's clock, on the sources' even
      // grid, in a phase and order that periodic sources share: only the
      // sequence number tells them apart.
      const SimTime now = q.next_time();
      const SimTime t = now + (now % 2 != 0 ? 1 : 0) + 2 * (i % 3);
      const Phase phase = i % 2 ? Phase::kRecord : Phase::kOperator;
      q.push(t, phase, 0, 100, i);
      ref.push(t, phase, 0, 100, i);
    }
    const Event a = q.pop(), b = ref.pop();
    INFO("pop " << i);
    REQUIRE(a.t_us == b.t_us);
    REQUIRE(a.kind == b.kind);
    REQUIRE(a.target == b.target);
    REQUIRE(a.k == b.k);
    ++compared;
  }
  CHECK(compared == 20000);
}
