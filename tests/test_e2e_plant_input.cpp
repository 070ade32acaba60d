// What reaches a plant's input, on a small heated tank
// (tests/fixtures/heated_tank.cpp: one heater over 0..u_max, T in degC):
// a command outside the declared range is clipped at the plant's input,
// counted and warned of, whatever the chain does; a network with no final
// clip is warned of and one whose clip reaches outside the range refused;
// a heater with no initial value starts at the plant's nominal, or the run
// is refused; an idle over-temperature guard does not hold the heater low
// at t = 0; and the winner records say when a win only equalled a bound.
#include <catch2/catch.hpp>

#include <algorithm>
#include <regex>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

// @p plant_params: the heated tank's params; @p actuators: an actuators block, or "".
void write_scenario(const TempDir& tmp, const std::string& plant_params, const std::string& actuators = "") {
  write_file(tmp.path() / "heated.yaml", fmt::format(R"(scenario: heated
duration: 30 min
sample_period: 2 s
operator_period: 10 s
seed: 1
plugin_path: ['{}']
plant:
  plugin: heated_tank
  params: {{{}}}
{}
schedules:
  sp_T: 30
metrics:
  switches_heater: {{kind: switches, mv: heater}}
  effective_switches_heater: {{kind: effective_switches, mv: heater}}
  T_max: {{kind: max, signal: T}}
)",
                                                     test_plugin_dir().string(), plant_params, actuators));
}

// A PI (tc) on the heater, and optionally an over-temperature guard on it
// (idle at the top of the range); @p clip: the network's last stage, or "".
void write_architecture(const TempDir& tmp, double Kc, bool guard, const std::string& clip) {
  const std::string guard_agent =
      guard ? "  - {name: guard, plugin: rule, mv: heater, period: operator,\n"
              "     params: {cv: T, sp: 60, constraint: upper, u_idle: 100, u_saturate: 0, pb: 2, rate_max: 10}}\n"
            : "";
  const std::string guard_stage = guard ? "        - min: [guard]\n" : "";
  write_file(tmp.path() / "arch.yaml", fmt::format(R"(architecture: pi_guard
agents:
  - {{name: tc, plugin: pi, mv: heater, period: sample, params: {{cv: T, sp: sp_T, Kc: {}, Ti: 600 s}}}}
{}orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      heater:
        - direct: tc
{}{})",
                                                   Kc, guard_agent, guard_stage,
                                                   clip.empty() ? "" : "        - " + clip + "\n"));
}

CommandResult cli(const TempDir& tmp, const std::string& command, const std::string& out = "run") {
  const std::string files = (tmp.path() / "heated.yaml").string() + " " + (tmp.path() / "arch.yaml").string();
  if (command == "validate") return run_cli("validate " + files);
  return run_cli(fmt::format("run {} --out {} -q", files, (tmp.path() / out).string()));
}

std::vector<double> column(const std::vector<std::vector<std::string>>& rows, const std::string& name) {
  const auto& h = rows.at(0);
  const auto it = std::find(h.begin(), h.end(), name);
  REQUIRE(it != h.end());
  std::vector<double> out;
  for (std::size_t i = 1; i < rows.size(); ++i) out.push_back(std::stod(rows[i][static_cast<std::size_t>(it - h.begin())]));
  return out;
}

std::vector<nlohmann::json> lines(const std::filesystem::path& file) {
  std::vector<nlohmann::json> out;
  std::istringstream in(read_file(file));
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("plant input: a chain with no clip on a 0..1 input is warned of, and its commands clipped at the plant") {
  TempDir tmp("e2e-input-noclip");
  write_scenario(tmp, "u_max: 1, gain: 80");
  write_architecture(tmp, 0.5, false, "");  // 0.5 per K: 10 at t = 0, ten times the range
  const auto v = cli(tmp, "validate");
  INFO(v.output);
  CHECK(v.exit_code == 0);
  CHECK_THAT(v.output, Catch::Contains("selector_chain: the network of MV 'heater' ends with no clip; the host clips "
                                       "its commands to the plant's range 0 to 1"));
  const auto r = cli(tmp, "run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("ends with no clip"));
  // One warning for the episode that starts at t = 0, not one per sample.
  CHECK_THAT(r.output, Catch::Contains("t = 0 s: selector_chain set heater to 10, outside the plant's range 0 to 1; "
                                       "the plant gets 1"));
  CHECK(count(r.output, "outside the plant's range") == 1);
  const auto rows = read_csv(tmp.path() / "run" / "trajectory.csv");
  const auto heater = column(rows, "heater");
  CHECK(*std::max_element(heater.begin(), heater.end()) == 1.0);
  CHECK(heater.front() == 1.0);
  const auto m = read_metrics(tmp.path() / "run");
  // Every arbitration (one per 2 s sample) whose command was above 1.
  const long at_top = std::count(heater.begin(), heater.end(), 1.0);
  CHECK(m.at("mv_outside_range_heater") >= 1.0);
  CHECK(m.at("mv_outside_range_heater") <= static_cast<double>(at_top));
  // The PI is told the clipped value for its back-calculation: the
  // orchestrator's record and the trajectory agree with what the plant got.
  const auto orch = lines(tmp.path() / "run" / "orchestrator.jsonl");
  REQUIRE_FALSE(orch.empty());
  CHECK(orch.front().at("proposals").at("tc") == 10.0);
  CHECK(orch.front().at("mv").at("heater") == 1.0);
}

TEST_CASE("plant input: a final clip outside the plant's range is refused at the clip, before the first sample") {
  TempDir tmp("e2e-input-wideclip");
  write_scenario(tmp, "u_max: 1");
  write_architecture(tmp, 0.5, false, "clip: [0, 100]");
  for (const char* command : {"validate", "run"}) {
    INFO(command);
    const auto r = cli(tmp, command);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK(std::regex_search(r.output, std::regex(R"(arch\.yaml:\d+:\d+: orchestrator\.params\.mvs\.heater\[1\]\.clip: )"
                                                 R"(the final clip of 'heater' is \[0, 100\], outside the plant's )"
                                                 R"(range 0 to 1)")));
    CHECK_FALSE(std::filesystem::exists(tmp.path() / "run" / "trajectory.csv"));
  }
}

TEST_CASE("plant input: a plant that declares no range is not clipped (0..100 is only assumed)") {
  TempDir tmp("e2e-input-norange");
  write_scenario(tmp, "declare_range: false");
  write_architecture(tmp, 8, false, "");  // 160 at t = 0
  const auto r = cli(tmp, "run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("gives input 'heater' no range"));
  CHECK_THAT(r.output, Catch::Contains("the plant declares no range for it either"));
  const auto heater = column(read_csv(tmp.path() / "run" / "trajectory.csv"), "heater");
  CHECK(heater.front() == Approx(160.0));
  CHECK(read_metrics(tmp.path() / "run").count("mv_outside_range_heater") == 0);
}

TEST_CASE("plant input: an actuator's initial value is given, or the plant's nominal, or a located error") {
  TempDir tmp("e2e-input-initial");
  write_architecture(tmp, 2, false, "clip: [0, 100]");
  SECTION("no actuators entry: the heater starts at the nominal the plant declares") {
    write_scenario(tmp, "nominal: 25");
    const auto r = cli(tmp, "run");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    // The steady state under 25 %: T_amb + 80 K * 0.25.
    CHECK(column(read_csv(tmp.path() / "run" / "trajectory.csv"), "T").front() == Approx(30.0));
  }
  SECTION("a given value wins over the nominal") {
    write_scenario(tmp, "nominal: 25", "actuators:\n  heater: {initial: 50}");
    const auto r = cli(tmp, "run");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(column(read_csv(tmp.path() / "run" / "trajectory.csv"), "T").front() == Approx(50.0));
  }
  SECTION("a nominal outside the declared range is refused, naming the plant") {
    write_scenario(tmp, "nominal: 120");
    const auto r = cli(tmp, "validate");
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("plant 'heated_tank' input 'heater': 'nominal' (120) must lie within its "
                                         "range 0 to 100"));
  }
  SECTION("neither: refused at the actuator's entry") {
    write_scenario(tmp, "has_nominal: false", "actuators:\n  heater: {lag: 10 s}");
    const auto r = cli(tmp, "validate");
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK(std::regex_search(r.output, std::regex(R"(heated\.yaml:11:3: actuators\.heater: MV 'heater' has no initial )"
                                                 R"(value: give actuators\.heater\.initial)")));
  }
  SECTION("neither, and no actuators block: refused at the plant") {
    write_scenario(tmp, "has_nominal: false");
    const auto r = cli(tmp, "run");
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("heated.yaml:8:3: plant.plugin: MV 'heater' has no initial value: give "
                                         "actuators.heater.initial (a number or a schedule); plant 'heated_tank' "
                                         "declares no nominal for it"));
    CHECK_FALSE(std::filesystem::exists(tmp.path() / "run" / "trajectory.csv"));
  }
}

TEST_CASE("plant input: an idle over-temperature guard does not hold the heater low at t = 0") {
  // The heater's initial value is left out: it starts at the plant's
  // nominal, 0 %. The PI asks 2 %/K * 20 K = 40 % at t = 0; the guard (T <=
  // 60 degC, MIN on the heater) is idle, far from its band.
  TempDir tmp("e2e-input-idle-guard");
  write_scenario(tmp, "");
  write_architecture(tmp, 2, true, "clip: [0, 100]");
  const auto r = cli(tmp, "run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto heater = column(read_csv(tmp.path() / "run" / "trajectory.csv"), "heater");
  CHECK(heater.front() == Approx(40.0));
  const auto guard = lines(tmp.path() / "run" / "agents" / "guard.jsonl");
  REQUIRE_FALSE(guard.empty());
  CHECK(guard.front().at("t") == 0.0);
  CHECK(guard.front().at("u") == 100.0);  // its idle value at once, not the 0 % applied slewed up by 1.67 %
  CHECK(guard.front().at("mode") == "IDLE");
  CHECK(guard.front().at("won") == false);
  for (const auto& line : guard) CHECK(line.at("won") == false);  // it never acts: T stays near 30 degC
  const auto tc = lines(tmp.path() / "run" / "agents" / "tc.jsonl");
  CHECK(tc.front().at("won") == true);
}

TEST_CASE("plant input: the winner record of an idle guard at the range's top says it only tied with the clip") {
  // The PI asks 6.25 %/K * 20 K = 125 % at t = 0; the idle guard's 100 % is
  // the lower of the two and "wins" the MIN stage, which the clip at 100
  // would have given anyway.
  TempDir tmp("e2e-input-tied");
  write_scenario(tmp, "");
  write_architecture(tmp, 6.25, true, "clip: [0, 100]");
  const auto r = cli(tmp, "run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto guard = lines(tmp.path() / "run" / "agents" / "guard.jsonl");
  REQUIRE_FALSE(guard.empty());
  const auto& first = guard.front();
  INFO(first.dump());
  CHECK(first.at("u") == 100.0);
  CHECK(first.at("won") == true);
  CHECK(first.at("mode") == "IDLE");
  CHECK(first.at("tied_with") == "clip");
  // Once the PI asks less than 100 % it wins, and the guard's lines lose the field.
  const auto later = std::find_if(guard.begin(), guard.end(), [](const nlohmann::json& l) { return !l.at("won"); });
  REQUIRE(later != guard.end());
  CHECK_FALSE(later->contains("tied_with"));
  const auto orch = lines(tmp.path() / "run" / "orchestrator.jsonl");
  REQUIRE_FALSE(orch.empty());
  CHECK(orch.front().at("winners").at("heater") == "guard");
  CHECK(orch.front().at("tied_with").at("heater") == "clip");
  CHECK(orch.front().at("proposals").at("tc") == 125.0);
  const auto tc = lines(tmp.path() / "run" / "agents" / "tc.jsonl");
  CHECK(tc.front().at("won") == false);
  CHECK_FALSE(tc.front().contains("tied_with"));
  // The raw count sees guard -> tc; the effective count sees nothing: only
  // tc ever held the heater off its bounds.
  const auto m = read_metrics(tmp.path() / "run");
  CHECK(m.at("switches_heater") >= 1.0);
  CHECK(m.at("effective_switches_heater") == 0.0);
}
