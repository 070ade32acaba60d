// The shipped agents on a plant that is not the barn: one tank,
// dh/dt = (q - k sqrt(h)) / A (tests/fixtures/tank_plant.cpp), whose MV is
// an inflow q in m3/s over 0..q_max, not a percentage. The rule and llm
// operators take their clip and slew limit from that range, the llm
// operator prints values in the plant's formats, with prompt files of the
// tank's own.
#include <catch2/catch.hpp>

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

constexpr double kQMax = 0.05;  // m3/s

void write_tank_scenario(const TempDir& tmp, const std::string& extra_plant = "") {
  write_file(tmp.path() / "tank.yaml", fmt::format(R"(scenario: tank
duration: 4 h
sample_period: 2 s
operator_period: 30 s
plugin_path: ['{}']
plant:
  plugin: tank_plant
  params: {{area: 100, k: 0.02, h_max: 8, q_max: {}{}}}
  initial: {{h: 2}}
actuators:
  q: {{initial: 0.02}}
schedules:
  sp_level: 1.5
metrics:
  h_end_iae: {{kind: iae, signal: h, ref: sp_level}}
  q_hours: {{kind: mv_hours, signal: q}}
)",
                                                   test_plugin_dir().string(), kQMax, extra_plant));
  // The tank's own prompt texts.
  write_file(tmp.path() / "prompts" / "system.txt", "You keep the level of a water tank safe. Answer in JSON.\n");
  write_file(tmp.path() / "prompts" / "identity.txt",
             "You are {{name}}. Keep the level {{cv}} {{relation}} {{sp}} {{unit}} by moving the inflow "
             "{{mv_label}} between {{u_idle}} and {{u_saturate}}.\n");
  write_file(tmp.path() / "prompts" / "state.txt",
             "t = {{t}} s: level {{y}} {{unit}}, last request {{prev_request}}; recent levels: {{measurements}}. "
             "The rule says {{recommended_mode}}.\n");
}

std::string rule_params(double u_idle) {
  return fmt::format("cv: h, sp: 1.0, constraint: lower, u_idle: {}, u_saturate: {}, pb: 0.2, rate_max: 10", u_idle,
                     kQMax);
}

void write_architecture(const TempDir& tmp, const std::string& name, const std::string& agent_block,
                        const std::string& top = "") {
  write_file(tmp.path() / (name + ".yaml"), fmt::format(R"(architecture: {}
{}
agents:
{}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      q:
        - direct: level
        - clip: [0, {}]
)",
                                                        name, top, agent_block, kQMax));
}

CommandResult run_tank(const TempDir& tmp, const std::string& arch, const std::string& out) {
  return run_cli(fmt::format("run {} {} --out {} -q", (tmp.path() / "tank.yaml").string(),
                             (tmp.path() / (arch + ".yaml")).string(), (tmp.path() / out).string()));
}

std::size_t column(const std::vector<std::vector<std::string>>& rows, const std::string& name) {
  const auto& h = rows.at(0);
  const auto it = std::find(h.begin(), h.end(), name);
  REQUIRE(it != h.end());
  return static_cast<std::size_t>(it - h.begin());
}

// The MV stays in the plant's range and moves at most 10 % of that range
// per minute, i.e. 0.0025 m3/s per 30 s poll, after the first request,
// which is not slewed: idle at t = 0, the agent asks u_idle (0) at once,
// from the initial 0.02.
void check_range_and_slew(const std::vector<std::vector<std::string>>& rows) {
  const std::size_t q = column(rows, "q");
  double lo = 1e9, hi = -1e9, largest_step = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double v = std::stod(rows[i][q]);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    if (i > 1) largest_step = std::max(largest_step, std::fabs(v - std::stod(rows[i - 1][q])));
  }
  CHECK(lo >= 0.0);
  CHECK(hi <= kQMax);
  CHECK(lo == Approx(0.0).margin(1e-12));  // IDLE drove it to the bottom of its range
  CHECK(largest_step <= 0.10 * kQMax * 30.0 / 60.0 + 1e-12);
  CHECK(std::stod(rows.at(1)[q]) == 0.0);
  // The limit is the range's: the steps come near it (a limit taken on a
  // 0..100 range would allow 5 per poll).
  CHECK(largest_step > 0.5 * 0.10 * kQMax * 30.0 / 60.0);
}

}  // namespace

TEST_CASE("a rule operator clips and slews an MV in m3/s by the plant's range") {
  TempDir tmp("mv-rule");
  write_tank_scenario(tmp);
  write_architecture(tmp, "rule_tank", fmt::format("  - {{name: level, plugin: rule, mv: q, period: operator, params: {{{}}}}}", rule_params(0.0)));
  auto r = run_tank(tmp, "rule_tank", "run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto rows = read_csv(tmp.path() / "run" / "trajectory.csv");
  check_range_and_slew(rows);
  // It holds the level inside its band: h >= sp - pb/2 once settled, and the
  // inflow that holds it (k sqrt(h) = 0.02) sits at alpha 0.4 of the band.
  const double h_end = std::stod(rows.back()[column(rows, "h")]);
  CHECK(h_end == Approx(1.02).margin(0.01));
  // mv_hours: the mean position of q in 0..q_max, times 4 h.
  double sum = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) sum += std::stod(rows[i][column(rows, "q")]) / kQMax * 2.0 / 3600.0;
  const auto m = nlohmann::json::parse(read_file(tmp.path() / "run" / "metrics.json"));
  CHECK(m.at("q_hours").get<double>() == Approx(sum).epsilon(1e-6));
}

TEST_CASE("an llm operator on the tank: its range, its formats, its own prompt files") {
  TempDir tmp("mv-llm");
  write_tank_scenario(tmp);
  write_architecture(tmp, "llm_tank",
                     fmt::format("  - {{name: level, plugin: llm, mv: q, period: operator, params: {{{}, Ti: 20 min, "
                                 "prompts: {{system: sys, identity: who, state: now}}}}}}",
                                 rule_params(0.0)),
                     "llm_backends:\n  operator: {plugin: emulated}\nprompts:\n  sys: prompts/system.txt\n"
                     "  who: prompts/identity.txt\n  now: prompts/state.txt\n");
  auto r = run_tank(tmp, "llm_tank", "run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  check_range_and_slew(read_csv(tmp.path() / "run" / "trajectory.csv"));
  // Every request carries the tank's words and the plant's formats: the
  // level with 3 decimals (".3f"), the inflow with 4 (".4f").
  const auto calls = read_file(tmp.path() / "run" / "llm" / "calls.jsonl");
  const auto first = nlohmann::json::parse(calls.substr(0, calls.find('\n')));
  const auto& messages = first.at("request").at("messages");
  CHECK(messages[0].at("content") == "You keep the level of a water tank safe. Answer in JSON.");
  CHECK(messages[1].at("content") ==
        "You are level. Keep the level h >= 1.000 m by moving the inflow q between 0.0000 and 0.0500.");
  CHECK_THAT(messages[3].at("content").get<std::string>(),
             Catch::StartsWith("t = 0 s: level 2.000 m, last request 0.0000; recent levels: 2.000."));  // u_idle before any
  CHECK(calls.find("dairy") == std::string::npos);
  // The stand-in is named in the manifest of the run that used it.
  CHECK_THAT(read_file(tmp.path() / "run" / "manifest.json"), Catch::Contains("emulated"));
}

TEST_CASE("a request outside the MV's range, a half range or a bad format is refused before the first sample") {
  TempDir tmp("mv-bad");
  write_tank_scenario(tmp);
  write_architecture(tmp, "bad_idle", fmt::format("  - {{name: level, plugin: rule, mv: q, period: operator, params: {{{}}}}}", rule_params(0.08)));
  auto r = run_tank(tmp, "bad_idle", "bad1");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("agents[0].params.u_idle: must be within the MV's range 0..0.05 m3/s, got 0.08"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "bad1" / "trajectory.csv"));

  // The initial MV outside the plant's range.
  write_architecture(tmp, "ok", fmt::format("  - {{name: level, plugin: rule, mv: q, period: operator, params: {{{}}}}}", rule_params(0.0)));
  auto r2 = run_cli(fmt::format("run {} {} --out {} -q --set actuators.q.initial=0.2", (tmp.path() / "tank.yaml").string(),
                                (tmp.path() / "ok.yaml").string(), (tmp.path() / "bad2").string()));
  INFO(r2.output);
  CHECK(r2.exit_code == 2);
  CHECK_THAT(r2.output, Catch::Contains("the initial value of 'q' is 0.2, outside its range 0 to 0.05 m3/s"));

  // A plant whose describe() gives a format {fmt} cannot use.
  write_tank_scenario(tmp, ", h_format: '.3q'");
  auto r3 = run_tank(tmp, "ok", "bad3");
  INFO(r3.output);
  CHECK(r3.exit_code == 2);
  CHECK_THAT(r3.output, Catch::Contains("plant 'tank_plant' state 'h': 'format' \".3q\" is not a {fmt} spec for a number"));
}

TEST_CASE("mode_flips on an agent that reports no mode is an error, not a count of 0") {
  TempDir tmp("mv-flips");
  write_tank_scenario(tmp);
  write_file(tmp.path() / "tank_flips.yaml",
             read_file(tmp.path() / "tank.yaml") + "  flips: {kind: mode_flips, agent: level}\n");
  write_architecture(tmp, "pi_tank",
                     "  - {name: level, plugin: pi, mv: q, period: sample, params: {cv: h, sp: sp_level, Kc: 0.05, Ti: 600}}");
  auto r = run_cli(fmt::format("run {} {} --out {} -q", (tmp.path() / "tank_flips.yaml").string(),
                               (tmp.path() / "pi_tank.yaml").string(), (tmp.path() / "flips").string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("metrics.flips.agent: agent 'level' reports no mode"));
  // Without the metric the PI loop runs, clipped to the range by the chain,
  // and brings the level to its setpoint.
  auto ok = run_tank(tmp, "pi_tank", "pi");
  INFO(ok.output);
  REQUIRE(ok.exit_code == 0);
  const auto rows = read_csv(tmp.path() / "pi" / "trajectory.csv");
  CHECK(std::stod(rows.back()[column(rows, "h")]) == Approx(1.5).margin(0.01));
}
