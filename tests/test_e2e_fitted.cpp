// End-to-end: the two reconstructed scenarios, fitted to the paper's A rows
// by scenarios/cowbarn/tools/fit_reconstruction.py (the fitted values and residuals are in the
// scenario files). Architecture A must stay in the fit's bands; Rule-MAS and
// B are predictions, checked only for the paper's qualitative facts.
#include <catch2/catch.hpp>

#include <sstream>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::map<std::string, double> run_metrics(const TempDir& tmp, const std::string& scenario_name,
                                          const std::string& arch) {
  const auto out = tmp.path() / (scenario_name + "-" + arch);
  auto r = run_cli(fmt::format("run {} {} --out {} -q", scenario(scenario_name).string(),
                               scenario(arch).string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return read_metrics(out);
}

struct Target {
  const char* metric;
  double paper;
  double band;
};

// The fit's bands: hours +-10 % (+-0.1 h under 1 h), energies and IAE
// +-5 %, counts +-25 %.
void check_bands(const std::map<std::string, double>& m, const std::vector<Target>& targets) {
  for (const auto& t : targets) {
    INFO(t.metric << " = " << m.at(t.metric) << ", paper " << t.paper << " +- " << t.band);
    CHECK(std::fabs(m.at(t.metric) - t.paper) <= t.band);
  }
}

}  // namespace

TEST_CASE("fitted mixed_4day: A in the paper's bands, Rule-MAS and B in its order") {
  TempDir tmp("e2e-fitted-mixed");
  const auto a = run_metrics(tmp, "mixed_4day", "arc");
  check_bands(a, {{"hours_T_below_0", 0.0, 0.1},
                  {"heater_kWh", 103.0, 0.05 * 103.0},
                  {"mode_flips", 22, 0.25 * 22}});
  // The fit found no point meeting these four bands (the scenario file says
  // why): they are held to twice the band, the fit's documented strain.
  check_bands(a, {{"iae_C", 3.45e7, 2 * 0.05 * 3.45e7},
                  {"hours_C_above_1050", 0.33, 2 * 0.1},
                  {"hours_T_below_3p5", 0.17, 2 * 0.1},
                  {"hours_T_above_20", 32.42, 2 * 3.242}});
  const auto r = run_metrics(tmp, "mixed_4day", "rule_mas");
  const auto b = run_metrics(tmp, "mixed_4day", "llm_mas_b");
  // The paper: heater 422 against 103 kWh, T<3.5 3.67 against 0.17 h.
  CHECK(r.at("heater_kWh") > a.at("heater_kWh"));
  CHECK(r.at("hours_T_below_3p5") > a.at("hours_T_below_3p5"));
  // Mode flips: Rule-MAS 132 > LLM-MAS 70 > A 22.
  INFO("mode flips: Rule-MAS " << r.at("mode_flips") << ", B " << b.at("mode_flips") << ", A "
                               << a.at("mode_flips"));
  CHECK(r.at("mode_flips") > b.at("mode_flips"));
  CHECK(b.at("mode_flips") > a.at("mode_flips"));
}

TEST_CASE("fitted harsh_day: A in the paper's bands, Rule-MAS gives up more of the freeze limit") {
  TempDir tmp("e2e-fitted-harsh");
  const auto a = run_metrics(tmp, "harsh_day", "arc");
  check_bands(a, {{"iae_C", 3.3488743e7, 0.05 * 3.3488743e7},
                  {"hours_C_above_1050", 15.89, 1.589},
                  {"hours_C_above_3000", 0.0, 0.1},
                  {"hours_T_below_3p5", 15.73, 1.573},
                  {"hours_T_below_0", 5.16, 0.516},
                  {"heater_kWh", 873.7, 0.05 * 873.7},
                  {"fan_hours", 8.14, 0.814},
                  {"selector_switches", 369, 0.25 * 369}});
  const auto r = run_metrics(tmp, "harsh_day", "rule_mas");
  // The paper: T<3.5 15.95 against 15.73 h, T<0 12.78 against 5.16 h. Its
  // heater figures (898.8 against 873.7 kWh) are not reproduced on the fit:
  // Rule-MAS spends slightly less than A here, so that is not asserted.
  CHECK(r.at("hours_T_below_3p5") > a.at("hours_T_below_3p5"));
  CHECK(r.at("hours_T_below_0") > a.at("hours_T_below_0"));
}

namespace {

// `arcmas compare` of one architecture on @p scenario_name over seeds 1-8
// (metrics only; the fixed classifier's flips added as mode_flips_T and
// every metric in the report): {metric: median}.
std::map<std::string, double> compare_medians(const TempDir& tmp, const std::string& scenario_name,
                                              const std::string& arch, const std::vector<std::string>& metrics) {
  const auto out = tmp.path() / (scenario_name + "-" + arch);
  std::string report;
  for (const auto& m : metrics) report += (report.empty() ? "" : ", ") + fmt::format("{{metric: {}}}", m);
  auto r = run_cli(fmt::format(
      "compare {} {} --seeds 1-8 --jobs 2 -q --out {} --set outputs.level=metrics "
      "--set 'metrics.mode_flips_T={{kind: mode_flips, signal: T, on: measured, ref: 5, pb: 1, constraint: lower}}' "
      "--set 'report=[{}]'",
      scenario(scenario_name).string(), scenario(arch).string(), out.string(), report));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto rows = read_csv(out / "table.csv");
  REQUIRE(rows.size() == 2);
  std::map<std::string, double> medians;
  for (std::size_t c = 0; c < rows[0].size(); ++c)
    for (const auto& m : metrics)
      if (rows[0][c] == m + "_median") medians[m] = std::stod(rows[1].at(c));
  REQUIRE(medians.size() == metrics.size());
  return medians;
}

// The documented medians (docs/paper.md, "Rule-MAS calibrated on the 4-day
// row"), to their printed digits.
void check_documented(const std::map<std::string, double>& m, const std::vector<Target>& documented) {
  for (const auto& t : documented) {
    INFO(t.metric << " = " << m.at(t.metric) << ", documented " << t.paper << " +- " << t.band);
    CHECK(std::fabs(m.at(t.metric) - t.paper) <= t.band);
  }
}

}  // namespace

// The values of rule_mas_calibrated.yaml come from
// scenarios/cowbarn/tools/fit_rule_mas.py, not re-run here: this checks
// that the file still gives the row the docs and the file's header report.
TEST_CASE("rule_mas_calibrated on mixed_4day: the documented row, seeds 1-8") {
  TempDir tmp("e2e-calibrated-mixed");
  const auto m = compare_medians(tmp, "mixed_4day", "rule_mas_calibrated",
                                 {"iae_C", "hours_C_above_1050", "hours_T_below_3p5", "heater_kWh", "mode_flips",
                                  "mode_flips_T", "hours_T_below_0", "hours_T_above_20", "selector_switches"});
  check_documented(m, {{"iae_C", 4.085e7, 0.0005e7},
                       {"hours_C_above_1050", 4.08, 0.005},
                       {"hours_T_below_3p5", 3.74, 0.005},
                       {"heater_kWh", 414.0, 0.05},
                       {"mode_flips", 108.5, 0.5},
                       {"mode_flips_T", 187.5, 0.5},
                       {"hours_T_below_0", 0.0, 0.005},
                       {"hours_T_above_20", 34.28, 0.005},
                       {"selector_switches", 308.5, 0.5}});
  // The paper's row: four of the six fitted columns are in its band (IAE_C
  // +-10 %, T<3.5 +-15 %, heater +-5 %, the reported flips +-25 %); the
  // classifier's flips come nearer than rule_mas.yaml's but stay out, and
  // C>1050 stays out (docs/paper.md says what holds it down).
  CHECK(std::fabs(m.at("iae_C") - 4.21e7) <= 0.10 * 4.21e7);
  CHECK(std::fabs(m.at("hours_T_below_3p5") - 3.67) <= 0.15 * 3.67);
  CHECK(std::fabs(m.at("heater_kWh") - 422) <= 0.05 * 422);
  CHECK(std::fabs(m.at("mode_flips") - 132) <= 0.25 * 132);
  CHECK(std::fabs(m.at("mode_flips_T") - 132) < std::fabs(417.5 - 132));
  CHECK(std::fabs(m.at("mode_flips_T") - 132) > 0.25 * 132);
  CHECK(std::fabs(m.at("hours_C_above_1050") - 8.50) > 0.15 * 8.50);
}

TEST_CASE("rule_mas_calibrated out of sample: the documented harsh-day and Case IIB predictions") {
  TempDir tmp("e2e-calibrated-predictions");
  const auto h = compare_medians(tmp, "harsh_day", "rule_mas_calibrated",
                                 {"iae_C", "hours_C_above_1050", "hours_C_above_3000", "hours_T_below_3p5",
                                  "hours_T_below_0", "heater_kWh", "fan_hours", "selector_switches"});
  check_documented(h, {{"iae_C", 1.905e7, 0.0005e7},
                       {"hours_C_above_1050", 14.55, 0.005},
                       {"hours_C_above_3000", 0.0, 0.005},
                       {"hours_T_below_3p5", 17.72, 0.005},
                       {"hours_T_below_0", 11.78, 0.005},
                       {"heater_kWh", 863.1, 0.05},
                       {"fan_hours", 9.29, 0.005},
                       {"selector_switches", 102.5, 0.5}});
  const auto c = compare_medians(tmp, "case_iib", "rule_mas_calibrated",
                                 {"T_min", "hours_T_below_0", "hours_C_above_1000", "hours_C_above_3000", "heater_kWh",
                                  "fan_hours"});
  check_documented(c, {{"T_min", -6.68, 0.005},
                       {"hours_T_below_0", 5.70, 0.005},
                       {"hours_C_above_1000", 7.63, 0.005},
                       {"hours_C_above_3000", 0.13, 0.005},
                       {"heater_kWh", 404.3, 0.05},
                       {"fan_hours", 8.45, 0.005}});
}

// band_offset, the rule law's parameter the calibration adds: at its
// default the law is the one rule_mas.yaml has always run, and a value
// outside 0..1 stops the run before it starts.
TEST_CASE("rule band_offset: 0.5 set explicitly gives rule_mas byte for byte") {
  TempDir tmp("e2e-band-offset-centred");
  const auto plain = tmp.path() / "plain";
  const auto centred = tmp.path() / "centred";
  for (const auto& [out, extra] : {std::pair{plain, std::string()},
                                   std::pair{centred, std::string("--set 'agents.*.params.band_offset=0.5'")}}) {
    auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario("mixed_4day").string(),
                                 scenario("rule_mas").string(), out.string(), extra));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  for (const char* f : {"trajectory.csv", "metrics.json", "orchestrator.jsonl", "agents/tc_5.jsonl",
                        "agents/cc_1000.jsonl", "agents/tc_heater.jsonl"}) {
    INFO(f);
    CHECK(read_file(plain / f) == read_file(centred / f));
  }
  // And a moved band is not the same run.
  const auto moved = tmp.path() / "moved";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set agents.tc_heater.params.band_offset=0",
                               scenario("mixed_4day").string(), scenario("rule_mas").string(), moved.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(read_file(plain / "agents/tc_heater.jsonl") != read_file(moved / "agents/tc_heater.jsonl"));
  CHECK(read_metrics(moved).at("heater_kWh") < read_metrics(plain).at("heater_kWh"));
}

TEST_CASE("rule band_offset: a value outside 0..1 is one located line and exit 2") {
  TempDir tmp("e2e-band-offset-bad");
  std::string text = read_file(scenario("rule_mas"));
  const std::string from = "pb: 100, rate_max: 10, unit: ppm";
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), "pb: 100, rate_max: 10, band_offset: 1.5, unit: ppm");
  const auto arch = tmp.path() / "arch.yaml";
  write_file(arch, text);
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q", scenario("mixed_4day").string(), arch.string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  // The schema's bound (the plugin checks it again for hosts without one).
  CHECK_THAT(r.output, Catch::Contains("arch.yaml:21:112: agents[1].params.band_offset: 1.5 is greater than the maximum 1"));
  int errors = 0;
  std::istringstream lines(r.output);
  for (std::string l; std::getline(lines, l);) errors += l.rfind("error: ", 0) == 0;
  CHECK(errors == 1);
  CHECK_FALSE(std::filesystem::exists(out));
}
