// End to end on the second plant: the real CLI on scenarios/quadtank/, the
// quadruple tank of Johansson (2000) at both of its operating points, with
// every architecture there.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::filesystem::path quadtank(const std::string& name) { return scenario(name, "quadtank"); }

std::filesystem::path run_ok(const TempDir& tmp, const std::string& scenario_name, const std::string& arch,
                             const std::string& extra = "") {
  const auto out = tmp.path() / (scenario_name + "-" + arch);
  auto r = run_cli(fmt::format("run {} {} --out {} -q {}", quadtank(scenario_name).string(), quadtank(arch).string(),
                               out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

/** Column @p name of a trajectory, as numbers. */
std::vector<double> column(const std::vector<std::vector<std::string>>& rows, const std::string& name) {
  const auto& h = rows.at(0);
  const auto it = std::find(h.begin(), h.end(), name);
  REQUIRE(it != h.end());
  const auto c = static_cast<std::size_t>(it - h.begin());
  std::vector<double> v;
  for (std::size_t i = 1; i < rows.size(); ++i) v.push_back(std::stod(rows[i][c]));
  return v;
}

/** The published constants (Johansson 2000, Tables 1 and 2) and the closed
 *  form of the steady state: h_i = (q_in,i / a_i)^2 / (2 g). */
struct Published {
  double k1, k2, g1, g2, v0;
  std::array<double, 4> table;  // the paper's levels [cm]
  std::array<double, 4> closed_form() const {
    const double a1 = 0.071, a2 = 0.057, a3 = 0.071, a4 = 0.057, two_g = 2 * 981.0;
    const double in3 = (1 - g2) * k2 * v0, in4 = (1 - g1) * k1 * v0;
    const double in1 = g1 * k1 * v0 + in3, in2 = g2 * k2 * v0 + in4;
    return {std::pow(in1 / a1, 2) / two_g, std::pow(in2 / a2, 2) / two_g, std::pow(in3 / a3, 2) / two_g,
            std::pow(in4 / a4, 2) / two_g};
  }
};
const Published kPMinus{3.33, 3.35, 0.70, 0.60, 3.00, {12.4, 12.7, 1.8, 1.4}};
const Published kPPlus{3.14, 3.29, 0.43, 0.34, 3.15, {12.6, 13.0, 4.8, 4.9}};

/** The architectures of scenarios/quadtank/ and the scenarios each runs on. */
std::map<std::string, std::vector<std::string>> architectures() {
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& e : std::filesystem::directory_iterator(source_dir() / "scenarios" / "quadtank")) {
    if (e.path().extension() != ".yaml") continue;
    const std::string name = e.path().stem().string();
    if (read_file(e.path()).find("\narchitecture: ") == std::string::npos) continue;
    if (name.rfind("minphase_", 0) == 0)
      out[name] = {"minphase"};
    else if (name.rfind("nonminphase_", 0) == 0)
      out[name] = {"nonminphase", "overflow"};
    else if (name == "open_loop")
      out[name] = {"nmp_step"};
    else
      out[name] = {};  // an architecture this test does not know: fails below
  }
  return out;
}

}  // namespace

TEST_CASE("quadtank: the solved steady state is the closed form to 1e-6 and near the paper's table") {
  TempDir tmp("e2e-qt-steady");
  for (const auto& [scenario_name, point] :
       std::vector<std::pair<std::string, Published>>{{"minphase", kPMinus}, {"nonminphase", kPPlus}}) {
    INFO(scenario_name);
    const auto dir = run_ok(tmp, scenario_name, scenario_name + "_pi", "--set duration=10");
    const auto manifest = nlohmann::json::parse(read_file(dir / "manifest.json"));
    const auto rows = read_csv(dir / "trajectory.csv");
    const auto expected = point.closed_form();
    for (int i = 0; i < 4; ++i) {
      const std::string h = fmt::format("h{}", i + 1);
      const double solved = column(rows, h).front();
      INFO(h << ": solved " << solved << " cm, closed form " << expected[i] << " cm, paper " << point.table[i]);
      CHECK(std::fabs(solved - expected[i]) <= 1e-6 * expected[i]);
      CHECK(std::fabs(solved - point.table[i]) <= 0.10 * point.table[i]);
      CHECK(manifest.dump().find(h) != std::string::npos);
    }
  }
}

TEST_CASE("quadtank: every architecture of scenarios/quadtank runs and holds its setpoints") {
  TempDir tmp("e2e-qt-all");
  const auto archs = architectures();
  // pi, override, controller, rule and llm at both points, and open_loop.
  REQUIRE(archs.size() == 11);
  for (const auto& [arch, scenarios] : archs) {
    INFO(arch);
    REQUIRE_FALSE(scenarios.empty());
    for (const auto& s : scenarios) {
      INFO(s);
      const auto dir = run_ok(tmp, s, arch);
      const auto m = read_metrics(dir);
      const auto rows = read_csv(dir / "trajectory.csv");
      const auto h1 = column(rows, "h1"), h2 = column(rows, "h2");
      for (const auto& h : {"h1", "h2", "h3", "h4"}) {
        const auto v = column(rows, h);
        CHECK(std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && x >= 0.0; }));
      }
      if (s == "minphase" || s == "nonminphase") {
        // Both setpoint steps and the inflow disturbance are rejected: each
        // level ends within 0.05 cm of its setpoint, without an override
        // in the way (the upper tanks stay below 16 cm here).
        CHECK(h1.back() == Approx(column(rows, "sp_h1").back()).margin(0.05));
        CHECK(h2.back() == Approx(column(rows, "sp_h2").back()).margin(0.05));
        CHECK(m.at("h3_max") < 16.0);
        CHECK(m.at("iae_h1") > 0.0);
        CHECK(m.at("settling_h1") > 0.0);
      }
    }
  }
}

TEST_CASE("quadtank: without overrides tank 3 overflows, with them it stays below its limit") {
  TempDir tmp("e2e-qt-overflow");
  const auto bare = read_metrics(run_ok(tmp, "overflow", "nonminphase_pi"));
  INFO("without overrides: h3_max = " << bare.at("h3_max"));
  CHECK(bare.at("h3_max") >= 20.0 - 1e-3);  // at the rim: it spills
  CHECK(bare.at("hours_h3_at_rim") > 0.0);
  for (const char* arch : {"nonminphase_override", "nonminphase_controller", "nonminphase_rule", "nonminphase_llm"}) {
    INFO(arch);
    const auto m = read_metrics(run_ok(tmp, "overflow", arch));
    INFO("h3_max = " << m.at("h3_max"));
    CHECK(m.at("h3_max") < 16.0);
    CHECK(m.at("hours_h3_above_limit") == 0.0);
    CHECK(m.at("switches_v2") >= 1.0);  // the guard took pump v2
    // The price: tank 1 cannot reach 19.5 cm with tank 3 held down.
    CHECK(m.at("iae_h1") > 2 * bare.at("iae_h1"));
  }
}

TEST_CASE("quadtank: the hard-coded controller is byte-identical to pi agents + selector_chain") {
  TempDir tmp("e2e-qt-swap");
  for (const auto& [s, point] : std::vector<std::pair<std::string, std::string>>{
           {"minphase", "minphase"}, {"nonminphase", "nonminphase"}, {"overflow", "nonminphase"}}) {
    INFO(s);
    const auto a = run_ok(tmp, s, point + "_override"), c = run_ok(tmp, s, point + "_controller");
    const std::string ta = read_file(a / "trajectory.csv"), tc = read_file(c / "trajectory.csv");
    CHECK(ta.size() > 10000);
    CHECK(ta == tc);
    CHECK(read_file(a / "metrics.json") == read_file(c / "metrics.json"));
  }
}

TEST_CASE("quadtank: a step along the zero's input direction at P+ shows the inverse response") {
  TempDir tmp("e2e-qt-nmp");
  const auto rows = read_csv(run_ok(tmp, "nmp_step", "open_loop") / "trajectory.csv");
  const auto h1 = column(rows, "h1"), h2 = column(rows, "h2");
  const double h10 = h1.front(), h20 = h2.front();
  // h1 ends higher, but first falls; h2 ends lower, but first rises.
  CHECK(h1.back() - h10 > 0.5);
  CHECK(*std::min_element(h1.begin(), h1.end()) < h10 - 0.1);
  CHECK(h2.back() - h20 < -0.5);
  CHECK(*std::max_element(h2.begin(), h2.end()) > h20 + 0.1);
  // The wrong-way move comes first: the extreme precedes the final crossing.
  const auto t_min1 = std::min_element(h1.begin(), h1.end()) - h1.begin();
  const auto t_cross1 = std::find_if(h1.begin() + t_min1, h1.end(), [&](double v) { return v > h10; }) - h1.begin();
  CHECK(t_min1 > 100);
  CHECK(t_cross1 > t_min1);
  CHECK(t_cross1 < static_cast<long>(h1.size()));
}

TEST_CASE("quadtank: the llm guards send the tank's own prompts and are labelled as the stand-in") {
  TempDir tmp("e2e-qt-llm");
  const auto dir = run_ok(tmp, "overflow", "nonminphase_llm");
  CHECK_THAT(read_file(dir / "manifest.json"), Catch::Contains("emulated"));
  const auto calls = read_file(dir / "llm" / "calls.jsonl");
  const auto first = nlohmann::json::parse(calls.substr(0, calls.find('\n')));
  const auto& messages = first.at("request").at("messages");
  CHECK_THAT(messages[0].at("content").get<std::string>(), Catch::StartsWith("You guard one tank of a quadruple-tank"));
  // The plant's formats: levels with two decimals, voltages with three.
  CHECK_THAT(calls, Catch::Contains("You are guard_4. You watch the level h4 [cm] of an upper tank and limit pump v1."));
  CHECK_THAT(calls, Catch::Contains("below it you ask for 10.000 V (no restriction), above it for 0.000 V"));
  CHECK_THAT(calls, Catch::Contains("t = 0 s: h4 = 4.99 cm (limit 15.00 cm"));
}
