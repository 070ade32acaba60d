// Setpoint-tracking metrics (iae and ise against a signal, overshoot,
// settling_time) on a plant whose response is known in closed form: the
// first-order lag x' = (u - x) / 100 s (tests/fixtures/lag_plant.cpp),
// started at x = 0 and fed a constant u by a chain with only an init stage.
// Then x(t) = u (1 - exp(-t / 100 s)), sampled every 2 s.
#include <catch2/catch.hpp>

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

constexpr double kTau = 100.0;
constexpr double kDt = 2.0;

// A lag-plant run with the given metrics block and schedules; returns its directory.
CommandResult run_lag(const TempDir& tmp, const std::string& name, double u, const std::string& duration,
                      const std::string& metrics, const std::string& schedules = "") {
  const auto dir = tmp.path();
  write_file(dir / (name + ".yaml"), fmt::format(R"(scenario: {}
duration: {}
sample_period: 2 s
plugin_path: ['{}']
plant:
  plugin: lag_plant
  initial: {{x: 0}}
actuators:
  u: {{initial: {}}}
{}
metrics:
{}
)",
                                                 name, duration, test_plugin_dir().string(), u, schedules, metrics));
  write_file(dir / "hold.yaml", fmt::format(R"(architecture: hold
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u:
        - init: {}
)",
                                            u));
  return run_cli(fmt::format("run {} {} --out {} -q", (dir / (name + ".yaml")).string(), (dir / "hold.yaml").string(),
                             (dir / name).string()));
}

nlohmann::json metrics_of(const TempDir& tmp, const std::string& name) {
  return nlohmann::json::parse(read_file(tmp.path() / name / "metrics.json"));
}

// The rectangle rule on the 2 s grid of g(x(t_k) - ref), t_k = 0, 2, ..., T - 2.
template <class G>
double grid_sum(double u, double ref, double T, G g) {
  double sum = 0;
  for (double t = 0; t < T - 1e-9; t += kDt) sum += g(u * (1 - std::exp(-t / kTau)) - ref) * kDt;
  return sum;
}

}  // namespace

TEST_CASE("iae and ise integrate the error against a constant or a signal reference") {
  TempDir tmp("metrics-track");
  auto r = run_lag(tmp, "lag", 50, "2000 s", R"(  iae_const: {kind: iae, signal: x, ref: 50}
  iae_signal: {kind: iae, signal: x, ref: sp}
  ise_signal: {kind: ise, signal: x, ref: sp}
  above: {kind: iae_above, signal: x, ref: 40}
)",
                   "schedules:\n  sp: 50\n");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto m = metrics_of(tmp, "lag");
  const double iae = grid_sum(50, 50, 2000, [](double e) { return std::fabs(e); });
  const double ise = grid_sum(50, 50, 2000, [](double e) { return e * e; });
  CHECK(m.at("iae_const").get<double>() == Approx(iae).epsilon(1e-6));
  CHECK(m.at("iae_signal").get<double>() == m.at("iae_const").get<double>());
  CHECK(m.at("ise_signal").get<double>() == Approx(ise).epsilon(1e-6));
  CHECK(m.at("above").get<double>() == Approx(grid_sum(50, 40, 2000, [](double e) { return std::max(0.0, e); })).epsilon(1e-6));
  // The continuous-time values they approximate: u tau and u^2 tau / 2.
  CHECK(iae == Approx(50 * kTau).epsilon(0.02));
  CHECK(ise == Approx(50 * 50 * kTau / 2).epsilon(0.03));
}

TEST_CASE("a signal reference follows a schedule: the error is taken against the value in force") {
  TempDir tmp("metrics-sched");
  // sp is 0 for the first 1000 s, then 50: the first half counts |x - 0|.
  auto r = run_lag(tmp, "lag", 50, "2000 s", "  iae: {kind: iae, signal: x, ref: sp}\n",
                   "schedules:\n  sp: {steps: [[0 s, 0], [1000 s, 50]]}\n");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  double expected = 0;
  for (double t = 0; t < 2000 - 1e-9; t += kDt) {
    const double x = 50 * (1 - std::exp(-t / kTau));
    expected += std::fabs(x - (t < 1000 ? 0.0 : 50.0)) * kDt;
  }
  CHECK(metrics_of(tmp, "lag").at("iae").get<double>() == Approx(expected).epsilon(1e-6));
}

TEST_CASE("overshoot and settling time of a first-order step response") {
  TempDir tmp("metrics-step");
  auto r = run_lag(tmp, "lag", 50, "2000 s", R"(  over_none: {kind: overshoot, signal: x, ref: 50}
  over_low_ref: {kind: overshoot, signal: x, ref: 40}
  settle_2pc: {kind: settling_time, signal: x, ref: 50}
  settle_5pc: {kind: settling_time, signal: x, ref: 50, band: 0.05}
  settle_abs: {kind: settling_time, signal: x, ref: 50, tolerance: 0.5}
  settle_late: {kind: settling_time, signal: x, ref: 50, from: 1000 s}
  settle_none: {kind: settling_time, signal: x, ref: x_meas}
)");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto m = metrics_of(tmp, "lag");
  // A first-order lag never passes its final value.
  CHECK(m.at("over_none").get<double>() == 0);
  // Against a reference of 40 the step is 40 and x ends at 50 (1 - e^-19.98):
  // 25 % past it.
  CHECK(m.at("over_low_ref").get<double>() == Approx(100 * (50 * (1 - std::exp(-1998 / kTau)) - 40) / 40).epsilon(1e-9));
  // |x - 50| = 50 e^{-t/tau} <= band * 50: t >= tau ln(1/band); the last
  // sample outside plus one sample.
  auto settle = [](double band_abs) {
    double last_out = -kDt;
    for (double t = 0; t < 2000 - 1e-9; t += kDt)
      if (50 * std::exp(-t / kTau) > band_abs) last_out = t;
    return last_out + kDt;
  };
  CHECK(m.at("settle_2pc").get<double>() == Approx(settle(1.0)));
  CHECK(m.at("settle_2pc").get<double>() == Approx(kTau * std::log(50.0)).margin(kDt));
  CHECK(m.at("settle_5pc").get<double>() == Approx(settle(2.5)));
  CHECK(m.at("settle_abs").get<double>() == Approx(settle(0.5)));
  // The band is relative to the step seen at `from`: from 1000 s the step
  // left is 50 e^-10, and x takes the same 391 s to close 98 % of it.
  CHECK(m.at("settle_late").get<double>() == Approx(settle(1.0)));
  // Against its own noise-free measurement there is no step at all: a
  // relative band has nothing to be relative to.
  CHECK(m.at("settle_none").is_null());
  CHECK_THAT(r.output, Catch::Contains("metric 'settle_none' is undefined for this run (there is no step"));
}

TEST_CASE("a response still outside its band at the end is undefined, not a number") {
  TempDir tmp("metrics-unsettled");
  auto r = run_lag(tmp, "lag", 50, "200 s", "  settle: {kind: settling_time, signal: x, ref: 50}\n");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(metrics_of(tmp, "lag").at("settle").is_null());
  CHECK_THAT(r.output, Catch::Contains("still outside its band at the end of the window"));
  // `arcmas run` prints it as such.
  CHECK_THAT(r.output, Catch::Contains("undefined"));
}

TEST_CASE("mv_hours and energy use the MV's range as the plant gives it") {
  TempDir tmp("metrics-mv");
  auto r = run_lag(tmp, "lag", 25, "3600 s", R"(  hours: {kind: mv_hours, signal: u}
  kwh: {kind: energy, signal: u, power: 2000}
)");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto m = metrics_of(tmp, "lag");
  // u = 25 of 0..100 for one hour.
  CHECK(m.at("hours").get<double>() == Approx(0.25).epsilon(1e-12));
  CHECK(m.at("kwh").get<double>() == Approx(0.5).epsilon(1e-12));
}

TEST_CASE("tracking metrics with bad keys are located before the first sample") {
  TempDir tmp("metrics-bad");
  auto bad = [&](const std::string& metrics, const std::string& expected) {
    auto r = run_lag(tmp, "bad", 50, "100 s", metrics);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(expected));
    CHECK_FALSE(std::filesystem::exists(tmp.path() / "bad" / "trajectory.csv"));
  };
  bad("  e: {kind: iae, signal: x, ref: nope}\n", "bad.yaml:12:29: metrics.e.ref: unknown signal 'nope'");
  bad("  e: {kind: settling_time, signal: x, ref: 50, band: 1.5}\n", "metrics.e.band");
  bad("  e: {kind: overshoot, signal: x, ref: 50, from: 50 s, to: 10 s}\n", "metrics.e.to: must be after 'from'");
  bad("  e: {kind: mv_hours, signal: x}\n", "'x' is not an MV column");
}
