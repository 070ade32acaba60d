// The sample tier, built from its sources alone (no scenario): every sample
// period from the start, the measured states (the true state plus
// counter-based noise from t = 0 on, none in the warm-up), the
// disturbances and the schedules become the run's signals.
#include <catch2/catch.hpp>

#include "plant/noise.hpp"
#include "sim/sample_tier.hpp"
#include "tier_fixture.hpp"

using namespace arcmas;
using namespace arcmas::test;
using nlohmann::json;

namespace {

constexpr SimTime s(double seconds) { return static_cast<SimTime>(seconds * 1e6); }

struct Setup {
  Setup()
      : plant({json::parse(R"({"knots": [[0, 0], [100, -10]]})"), json(80), json(0.001), json(300)}),
        setpoint(Profile::parse(json::parse(R"({"steps": [[0, 1000], [4, 900]]})"), "/sp")) {
    SampleSources in;
    in.period = s(2);
    in.seed = 11;
    in.noise_sigma = {15.0, 0.0};  // C noisy, T exact
    in.noise_key = {signal_key("C"), signal_key("T")};
    in.system = plant.system.get();
    in.first_disturbance = 2;
    in.first_schedule = 6;
    in.schedules = {setpoint.get()};
    state.x = {1500.0, 3.0, 50.0};  // C, T, the fan's lag
    state.signals.assign(7, 0.0);
    tier = std::make_unique<SampleTier>(std::move(in), state);
  }
  HandBuiltPlant plant;
  std::unique_ptr<Profile> setpoint;
  RunState state;
  std::unique_ptr<SampleTier> tier;
};

}  // namespace

TEST_CASE("sample tier: one event every sample period from the start, in the measurement phase") {
  Setup u;
  EventQueue q;
  u.tier->schedule(q, 1, s(-4), s(10));
  CHECK(q.peek().phase == Phase::kMeasurement);
  CHECK(q.peek().kind == 1);
  CHECK(event_times(q, s(6)) == std::vector<SimTime>{s(-4), s(-2), s(0), s(2), s(4)});
}

TEST_CASE("sample tier: the measurement is the state plus the noise drawn for (seed, signal, t), from t = 0 on") {
  Setup u;
  EventQueue q;
  u.tier->schedule(q, 0, s(-2), s(10));
  CHECK(handle_instant(q, *u.tier) == s(-2));
  CHECK(u.state.signals[0] == 1500.0);  // the warm-up is not noisy
  CHECK(u.state.signals[1] == 3.0);
  CHECK(u.state.samples == 1);

  CHECK(handle_instant(q, *u.tier) == s(0));
  CHECK(handle_instant(q, *u.tier) == s(2));
  const double expected = 1500.0 + 15.0 * gaussian(11, signal_key("C"), s(2));
  CHECK(u.state.signals[0] == expected);
  CHECK(u.state.signals[0] != 1500.0);
  CHECK(u.state.signals[1] == 3.0);  // sigma 0: exact
  // The disturbances as the plant holds them (T_out interpolated), then the schedule.
  CHECK(u.state.signals[2] == Approx(-0.2));
  CHECK(u.state.signals[3] == 80.0);
  CHECK(u.state.signals[6] == 1000.0);
  CHECK(u.state.samples == 3);

  // At 4 s: a new noise draw on the new state, and the schedule's step.
  u.state.x[0] = 1600.0;
  CHECK(handle_instant(q, *u.tier) == s(4));
  CHECK(u.state.signals[0] == 1600.0 + 15.0 * gaussian(11, signal_key("C"), s(4)));
  CHECK(u.state.signals[0] - 1600.0 != expected - 1500.0);
  CHECK(u.state.signals[6] == 900.0);
}
