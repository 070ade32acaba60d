// End-to-end: the real CLI on the repository's cow-barn YAML, Architecture A
// (monolithic cowbarn_arc) and its validation swap (six pi agents and the
// selector_chain orchestrator).
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::filesystem::path run_ok(const TempDir& tmp, const std::string& scenario_name, const std::string& arch,
                             const std::string& extra = "") {
  const auto out = tmp.path() / (scenario_name + "-" + arch);
  auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario(scenario_name).string(),
                               scenario(arch).string(), out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

void require_within(double value, double target, double tolerance, const char* what) {
  INFO(what << " = " << value << ", paper " << target << " +- " << tolerance);
  CHECK(std::fabs(value - target) <= tolerance);
}

}  // namespace

TEST_CASE("Case IIB with Architecture A lands in the paper's bands") {
  TempDir tmp("e2e-case-iib");
  auto m = read_metrics(run_ok(tmp, "case_iib", "arc"));
  // The paper's row: T_min -6.1 degC, T<0 3.62 h, C>1000 7.57 h, C>3000 0.61 h,
  // heater 418 kWh, fan 8.44 h. Bands: T_min +-0.3 degC, hours +-10 %,
  // heater and fan +-3 %.
  require_within(m.at("T_min"), -6.1, 0.3, "T_min");
  require_within(m.at("hours_T_below_0"), 3.62, 0.362, "hours_T_below_0");
  require_within(m.at("hours_C_above_1000"), 7.57, 0.757, "hours_C_above_1000");
  require_within(m.at("hours_C_above_3000"), 0.61, 0.061, "hours_C_above_3000");
  require_within(m.at("heater_kWh"), 418, 418 * 0.03, "heater_kWh");
  require_within(m.at("fan_hours"), 8.44, 8.44 * 0.03, "fan_hours");
}

TEST_CASE("mixed_4day with Architecture A shows the paper's qualitative facts") {
  TempDir tmp("e2e-mixed");
  auto m = read_metrics(run_ok(tmp, "mixed_4day", "arc"));
  CHECK(m.at("hours_T_below_0") == 0.0);
  CHECK(m.at("hours_C_above_1050") < 1.0);
  CHECK(m.at("hours_T_below_3p5") < 1.0);
  CHECK(m.at("hours_C_above_3000") == 0.0);
}

TEST_CASE("harsh_day with Architecture A gives up the freeze limit, not the sick limit") {
  TempDir tmp("e2e-harsh");
  auto m = read_metrics(run_ok(tmp, "harsh_day", "arc"));
  CHECK(m.at("C_max") < 3000.0);
  CHECK(m.at("hours_C_above_3000") == 0.0);
  CHECK(m.at("hours_T_below_0") > 1.0);  // T is held at the 0 degC line for hours
}

TEST_CASE("the validation swap reproduces the monolith byte for byte") {
  TempDir tmp("e2e-swap");
  for (const char* s : {"case_iib", "mixed_4day", "harsh_day"}) {
    INFO("scenario " << s);
    const auto a = run_ok(tmp, s, "arc");
    const auto mas = run_ok(tmp, s, "arc_mas");
    const std::string ta = read_file(a / "trajectory.csv"), tm = read_file(mas / "trajectory.csv");
    CHECK(ta.size() > 1000);
    CHECK(ta == tm);
    CHECK(read_file(a / "metrics.json") == read_file(mas / "metrics.json"));
  }
}

TEST_CASE("the trajectory has the declared columns and the winners by name") {
  TempDir tmp("e2e-columns");
  const auto dir = run_ok(tmp, "case_iib", "arc_mas", "--set duration=600");
  auto rows = read_csv(dir / "trajectory.csv");
  REQUIRE(rows.size() == 301);  // header + 600 s / 2 s
  const auto& h = rows[0];
  for (const char* c : {"t", "C", "T", "C_meas", "T_meas", "u1", "u2", "u1_act", "u2_act", "T_out", "n_cows",
                        "u0", "sp_cc_1000", "u1_winner", "u2_winner"})
    CHECK(std::find(h.begin(), h.end(), c) != h.end());
  CHECK(rows[1][0] == "0");
  CHECK(rows[2][0] == "2");
  CHECK(rows.back()[0] == "598");
  const auto w1 = std::find(h.begin(), h.end(), "u1_winner") - h.begin();
  CHECK(rows[1][static_cast<std::size_t>(w1)] == "u0");  // T = 7.2 degC, C = 950 ppm: nothing binds
  CHECK(std::filesystem::exists(dir / "agents" / "tc_5.jsonl"));
  CHECK(std::filesystem::exists(dir / "orchestrator.jsonl"));
}
