// The disturbance tier: an event at each breakpoint of the profiles within
// the run, and at each the plant's held disturbances re-read and the
// integrator told to restart; nothing in between.
#include <catch2/catch.hpp>

#include "sim/disturbance_tier.hpp"
#include "tier_fixture.hpp"

using namespace arcmas;
using namespace arcmas::test;
using nlohmann::json;

namespace {
constexpr SimTime s(double seconds) { return static_cast<SimTime>(seconds * 1e6); }
}  // namespace

TEST_CASE("disturbance tier: at a breakpoint the held disturbance takes its new value and the integrator restarts") {
  // T_out steps from 0 to -10 at 100 s and to -5 at 700 s (past the run).
  HandBuiltPlant p({json::parse(R"({"steps": [[0, 0], [100, -10], [700, -5]]})"), json(80), json(0.001), json(300)});
  RunState state;
  DisturbanceTier tier(*p.system, p.profiles[0]->breakpoints(s(600)), state);

  EventQueue q;
  tier.schedule(q, 3, s(-10), s(600));
  REQUIRE(!q.empty());
  CHECK(q.next_time() == s(100));
  CHECK(q.peek().kind == 3);
  CHECK(q.peek().phase == Phase::kDisturbance);

  std::vector<double> d;
  p.system->disturbances_at(100.0, d);
  CHECK(d[0] == 0);  // held until the tier re-reads it
  CHECK_FALSE(state.reinit);
  CHECK(handle_instant(q, tier) == s(100));
  p.system->disturbances_at(100.0, d);
  CHECK(d[0] == -10);
  CHECK(d[1] == 80);
  CHECK(state.reinit);
  // The breakpoint at 700 s lies past the end: no further event.
  CHECK(q.empty());
}

TEST_CASE("disturbance tier: only breakpoints before the end are scheduled, once each") {
  HandBuiltPlant p({json::parse(R"({"steps": [[0, 0], [100, -10], [200, -5], [300, 0]]})"), json(80), json(0.001),
                    json(300)});
  RunState state;
  DisturbanceTier tier(*p.system, {s(100), s(200), s(300)}, state);
  EventQueue q;
  tier.schedule(q, 0, 0, s(300));
  CHECK(event_times(q, s(1000)) == std::vector<SimTime>{s(100), s(200)});
}
