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
