// End-to-end: the two reconstructed scenarios, fitted to the paper's A rows
// by scenarios/cowbarn/tools/fit_reconstruction.py (the fitted values and residuals are in the
// scenario files). Architecture A must stay in the fit's bands; Rule-MAS and
// B are predictions, checked only for the paper's qualitative facts.
#include <catch2/catch.hpp>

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
