// Metrics are generic: a metric declared in YAML (here through --set) is
// computed by kind on the sample grid; these checks work the values out by
// hand.
#include <catch2/catch.hpp>

#include <map>
#include <set>
#include <string>
#include <vector>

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
      "--set 'metrics.u2_energy={kind: energy, signal: u2_act, power: 36000}' "
      "--set 'metrics.u1_hours={kind: mv_hours, signal: u1}'";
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
  // energy: 36 kW times the heater's position in its 0..100 % range, over
  // time; mv_hours: the fan's position, in hours. Both from the trajectory.
  const auto rows = read_csv(out / "trajectory.csv");
  const auto& h = rows[0];
  const auto u1 = static_cast<std::size_t>(std::find(h.begin(), h.end(), "u1") - h.begin());
  const auto u2 = static_cast<std::size_t>(std::find(h.begin(), h.end(), "u2_act") - h.begin());
  double kwh = 0, hours = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    kwh += 36000 * std::stod(rows[i][u2]) / 100 * 2 / 3.6e6;
    hours += std::stod(rows[i][u1]) / 100 * 2 / 3600;
  }
  CHECK(m.at("u2_energy") == Approx(kwh).epsilon(1e-9));
  CHECK(m.at("u2_energy") > 1.0);
  CHECK(m.at("u1_hours") == Approx(hours).epsilon(1e-9));
  CHECK(m.at("u1_hours") > 0.1);
}

TEST_CASE("mv_hours and energy refuse a column that is not an MV") {
  TempDir tmp("e2e-metric-mv");
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set 'metrics.e={{kind: energy, signal: u0, power: 1}}'",
                               scenario("case_iib").string(), scenario("arc").string(), (tmp.path() / "run").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("metrics.e.signal: 'u0' is not an MV column"));
}

namespace {

// Per MV of a trajectory: the changes of its winner column and the rows its
// conditioning column names each stage in.
struct Columns {
  long changes{0};
  std::map<std::string, long> conditioned;
  std::set<std::string> winners;
};

Columns count_columns(const std::vector<std::vector<std::string>>& rows, const std::string& mv) {
  const auto& h = rows[0];
  const auto w = static_cast<std::size_t>(std::find(h.begin(), h.end(), mv + "_winner") - h.begin());
  const auto c = static_cast<std::size_t>(std::find(h.begin(), h.end(), mv + "_conditioned") - h.begin());
  REQUIRE(w < h.size());
  REQUIRE(c < h.size());
  Columns out;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (i >= 2) out.changes += rows[i][w] != rows[i - 1][w];
    out.winners.insert(rows[i][w]);
    if (!rows[i][c].empty()) ++out.conditioned[rows[i][c]];
  }
  return out;
}

}  // namespace

TEST_CASE("selector_switches counts, per MV, the agent changes the trajectory shows, and clips apart") {
  TempDir tmp("e2e-switches");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=8h", scenario("case_iib").string(),
                               scenario("arc").string(), out.string()));
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(out / "trajectory.csv");
  Columns u1 = count_columns(rows, "u1"), u2 = count_columns(rows, "u2");
  auto m = read_metrics(out);
  CHECK(u1.changes > 10);
  CHECK(m.at("selector_switches_u1") == static_cast<double>(u1.changes));
  CHECK(m.at("selector_switches_u2") == static_cast<double>(u2.changes));
  // The unsuffixed count is u1's, the paper's.
  CHECK(m.at("selector_switches") == m.at("selector_switches_u1"));
  // The clip is a conditioning stage: never a winner, counted on its own.
  CHECK(u1.winners.count("clip") == 0);
  CHECK(u2.winners.count("clip") == 0);
  const long clipped = u1.conditioned["clip"] + u2.conditioned["clip"];
  CHECK(clipped > 0);  // the heater sits at 100 % in the deep cold
  CHECK(m.at("samples_clipped") == static_cast<double>(clipped));
  CHECK(m.at("samples_rate_limited") == 0);  // cowbarn_arc has no rate limit
}

TEST_CASE("B's rate limit conditions the MV without winning it") {
  TempDir tmp("e2e-switches-b");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=8h", scenario("case_iib").string(),
                               scenario("llm_mas_b").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(out / "trajectory.csv");
  Columns u1 = count_columns(rows, "u1"), u2 = count_columns(rows, "u2");
  auto m = read_metrics(out);
  for (const char* stage : {"clip", "rate_limit"}) {
    CHECK(u1.winners.count(stage) == 0);
    CHECK(u2.winners.count(stage) == 0);
  }
  CHECK(u1.conditioned["rate_limit"] > 100);
  CHECK(m.at("samples_rate_limited") ==
        static_cast<double>(u1.conditioned["rate_limit"] + u2.conditioned["rate_limit"]));
  CHECK(m.at("samples_clipped") == static_cast<double>(u1.conditioned["clip"] + u2.conditioned["clip"]));
  CHECK(m.at("selector_switches_u1") == static_cast<double>(u1.changes));
  CHECK(m.at("selector_switches_u2") == static_cast<double>(u2.changes));
  // Every winner is one of the chain's agents or the init.
  for (const auto& w : u1.winners)
    CHECK((w == "u0" || w == "tc_5" || w == "cc_1000" || w == "tc_20" || w == "tc_0" || w == "cc_3000"));
  for (const auto& w : u2.winners) CHECK(w == "tc_heater");
}

TEST_CASE("a conditioned metric on a stage the arbiter lacks counts nothing") {
  TempDir tmp("e2e-conditioned");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format(
      "run {} {} --out {} -q --set duration=1h "
      "--set 'metrics.x={{kind: conditioned, stage: deadband}}' "
      "--set 'metrics.any={{kind: conditioned}}' "
      "--set 'metrics.u2_clip={{kind: conditioned, stage: clip, mv: u2}}'",
      scenario("case_iib").string(), scenario("arc").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto m = read_metrics(out);
  CHECK(m.at("x") == 0);
  auto rows = read_csv(out / "trajectory.csv");
  Columns u1 = count_columns(rows, "u1"), u2 = count_columns(rows, "u2");
  CHECK(m.at("u2_clip") == static_cast<double>(u2.conditioned["clip"]));
  CHECK(m.at("any") == static_cast<double>(u1.conditioned["clip"] + u2.conditioned["clip"]));
}

TEST_CASE("a metric on an unknown signal is bad input") {
  TempDir tmp("e2e-metric-bad");
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set 'metrics.x={{kind: min, signal: Tx}}'",
                               scenario("case_iib").string(), scenario("arc").string(), (tmp.path() / "run").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("metrics.x.signal: unknown signal 'Tx'"));
}

TEST_CASE("the cow-barn scenarios report the threshold metrics on the measurement as well") {
  TempDir tmp("e2e-meas");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=8h", scenario("case_iib").string(),
                               scenario("arc").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(out / "trajectory.csv");
  const auto& h = rows[0];
  auto col = [&](const std::string& name) {
    const auto i = static_cast<std::size_t>(std::find(h.begin(), h.end(), name) - h.begin());
    REQUIRE(i < h.size());
    return i;
  };
  const std::size_t T = col("T"), T_meas = col("T_meas"), C = col("C"), C_meas = col("C_meas");
  // Recorded every 2 s, the sample period: each row is 2 s.
  double below0 = 0, below0_meas = 0, above1000 = 0, above1000_meas = 0, tmin_meas = 1e300;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double t = std::stod(rows[i][T]), tm = std::stod(rows[i][T_meas]);
    const double c = std::stod(rows[i][C]), cm = std::stod(rows[i][C_meas]);
    below0 += t < 0 ? 2.0 : 0.0;
    below0_meas += tm < 0 ? 2.0 : 0.0;
    above1000 += c > 1000 ? 2.0 : 0.0;
    above1000_meas += cm > 1000 ? 2.0 : 0.0;
    tmin_meas = std::min(tmin_meas, tm);
  }
  auto m = read_metrics(out);
  CHECK(m.at("hours_T_below_0") == Approx(below0 / 3600.0).epsilon(1e-12));
  CHECK(m.at("hours_T_below_0_meas") == Approx(below0_meas / 3600.0).epsilon(1e-12));
  CHECK(m.at("hours_C_above_1000") == Approx(above1000 / 3600.0).epsilon(1e-12));
  CHECK(m.at("hours_C_above_1000_meas") == Approx(above1000_meas / 3600.0).epsilon(1e-12));
  CHECK(m.at("T_min_meas") == tmin_meas);
  // The noise makes them differ: the measured CO2 crosses 1000 ppm more often.
  CHECK(m.at("hours_C_above_1000_meas") != m.at("hours_C_above_1000"));
  for (const char* k : {"hours_T_below_3p5_meas", "hours_T_above_20_meas", "hours_C_above_1050_meas",
                        "hours_C_above_3000_meas", "C_max_meas"})
    CHECK(m.count(k) == 1);
  // The other two cow-barn scenarios declare them too.
  for (const char* s : {"mixed_4day", "harsh_day"}) {
    const auto o = tmp.path() / s;
    auto rs = run_cli(fmt::format("run {} {} --out {} -q --set duration=1h", scenario(s).string(),
                                  scenario("arc").string(), o.string()));
    REQUIRE(rs.exit_code == 0);
    auto ms = read_metrics(o);
    for (const char* k : {"T_min_meas", "hours_T_below_0_meas", "hours_T_below_3p5_meas", "hours_T_above_20_meas",
                          "hours_C_above_1000_meas", "hours_C_above_1050_meas", "hours_C_above_3000_meas"})
      CHECK(ms.count(k) == 1);
  }
}
