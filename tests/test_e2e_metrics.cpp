// Metrics are generic: a metric declared in YAML (here through --set) is
// computed by kind on the sample grid; these checks work the values out by
// hand.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;

TEST_CASE("a metric declared in YAML is computed as its kind says") {
  TempDir tmp("e2e-metric");
  const auto out = tmp.path() / "run";
  // 3 h; u0 = 50 % for the first hour, then 40 %; T_out ramps 0 -> -10 degC
  // over the first hour and then holds.
  const std::string sets =
      "--set duration=3h "
      "--set 'schedules.u0={steps: [[0, 50], [1 h, 40]]}' "
      "--set 'disturbances.T_out={knots: [[0, 0], [1 h, -10]]}' "
      "--set 'metrics.u0_hours_above_45={kind: time_above, signal: u0, threshold: 45}' "
      "--set 'metrics.u0_integral={kind: integral, signal: u0, scale: 2}' "
      "--set 'metrics.T_out_min={kind: min, signal: T_out}' "
      "--set 'metrics.T_out_iae={kind: iae, signal: T_out, ref: -4}' "
      "--set 'metrics.T_out_above={kind: iae_above, signal: T_out, ref: -4}' "
      "--set 'metrics.u0_energy={kind: energy, signal: u0, power: 36000}' "
      "--set 'metrics.u0_hours={kind: mv_hours, signal: u0}'";
  auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(), scenario("arc").string(),
                               out.string(), sets));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto m = read_metrics(out);

  CHECK(m.at("u0_hours_above_45") == Approx(1.0).epsilon(1e-12));
  // integral of 2*u0: 2 * (50 * 3600 + 40 * 7200) = 936000
  CHECK(m.at("u0_integral") == Approx(936000.0).epsilon(1e-12));
  CHECK(m.at("T_out_min") == -10.0);
  // On the 2 s grid: T_out(k) = -10 * 2k / 3600 for k < 1800, then -10.
  double iae = 0, above = 0;
  for (int k = 0; k < 5400; ++k) {
    const double x = k < 1800 ? -10.0 * 2 * k / 3600.0 : -10.0;
    iae += std::fabs(x + 4) * 2;
    above += std::max(0.0, x + 4) * 2;
  }
  CHECK(m.at("T_out_iae") == Approx(iae).epsilon(1e-9));
  CHECK(m.at("T_out_above") == Approx(above).epsilon(1e-9));
  // energy: 36 kW * u0/100 over time: (0.5 * 1 h + 0.4 * 2 h) * 36 kW = 46.8 kWh
  CHECK(m.at("u0_energy") == Approx(46.8).epsilon(1e-12));
  // mv_hours: 0.5 * 1 h + 0.4 * 2 h = 1.3 h
  CHECK(m.at("u0_hours") == Approx(1.3).epsilon(1e-12));
}

TEST_CASE("selector_switches counts the winner changes the trajectory shows") {
  TempDir tmp("e2e-switches");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=8h", scenario("case_iib").string(),
                               scenario("arc").string(), out.string()));
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(out / "trajectory.csv");
  const auto& h = rows[0];
  const auto w1 = static_cast<std::size_t>(std::find(h.begin(), h.end(), "u1_winner") - h.begin());
  const auto w2 = static_cast<std::size_t>(std::find(h.begin(), h.end(), "u2_winner") - h.begin());
  long changes = 0;
  for (std::size_t i = 2; i < rows.size(); ++i)
    changes += (rows[i][w1] != rows[i - 1][w1]) + (rows[i][w2] != rows[i - 1][w2]);
  auto m = read_metrics(out);
  CHECK(changes > 10);
  CHECK(m.at("selector_switches") == static_cast<double>(changes));
}

TEST_CASE("a metric on an unknown signal is bad input") {
  TempDir tmp("e2e-metric-bad");
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set 'metrics.x={{kind: min, signal: Tx}}'",
                               scenario("case_iib").string(), scenario("arc").string(), (tmp.path() / "run").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("metrics.x.signal: unknown signal 'Tx'"));
}
