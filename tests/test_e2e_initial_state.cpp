// Initial state: the plant's steady state under the t = 0 inputs unless the
// scenario gives one; an optional noise-free warm-up before t = 0.
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::vector<std::vector<std::string>> run_rows(const TempDir& tmp, const std::string& name, const std::string& sets) {
  const auto out = tmp.path() / name;
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=600 {}", scenario("case_iib").string(),
                               scenario("arc").string(), out.string(), sets));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return read_csv(out / "trajectory.csv");
}

double cell(const std::vector<std::vector<std::string>>& rows, std::size_t row, const char* col) {
  const auto& h = rows[0];
  return std::stod(rows[row][static_cast<std::size_t>(std::find(h.begin(), h.end(), col) - h.begin())]);
}

}  // namespace

TEST_CASE("the default initial state is the steady state under the t = 0 inputs") {
  TempDir tmp("init-steady");
  auto rows = run_rows(tmp, "steady", "");
  // Case IIB at u1 = u0 = 50 %, u2 = 0, T_out = 0, 80 cows: Q = 0.1 + 14.9 * 0.5.
  const double Q = 0.1 + 14.9 * 0.5;
  CHECK(cell(rows, 1, "C") == Approx(420 + 80 * 5e-5 * 1e6 / Q).epsilon(1e-12));
  CHECK(cell(rows, 1, "T") == Approx(80 * 1000 / (1.2 * 1005 * Q + 2000)).epsilon(1e-12));
  CHECK(cell(rows, 1, "u1_act") == 50);
  CHECK(cell(rows, 1, "u2_act") == 0);
  // Nothing moves before the controllers see noise: the state after 2 s equals it.
  CHECK(cell(rows, 2, "C") == Approx(cell(rows, 1, "C")).epsilon(1e-9));
}

TEST_CASE("a given initial state is used as it is") {
  TempDir tmp("init-given");
  auto rows = run_rows(tmp, "given", "--set plant.initial.C=2000");
  CHECK(cell(rows, 1, "C") == 2000);
}

TEST_CASE("a warm-up runs the loop noise-free before t = 0") {
  TempDir tmp("init-warmup");
  auto cold = run_rows(tmp, "cold", "--set plant.initial.C=2000");
  auto warm = run_rows(tmp, "warm", "--set plant.initial.C=2000 --set warmup=4h");
  CHECK(cell(warm, 1, "t") == 0);
  CHECK(warm.size() == cold.size());
  // Four hours of closed loop bring C from 2000 ppm back near the nominal 950.
  CHECK(cell(warm, 1, "C") < 1010);
  CHECK(cell(warm, 1, "C") > 900);
}

namespace {

// A one-tank plant (tests/fixtures/tank_plant.cpp) fed a constant inflow q
// by a selector chain with nothing but an init stage. Its plugin_path is
// relative to the scenario file, not to the tests' working directory.
std::filesystem::path write_tank_run(const TempDir& tmp, const std::string& plant_params, const std::string& initial,
                                     double q) {
  write_file(tmp.path() / "tank.yaml", fmt::format(R"(scenario: tank
duration: 20 s
sample_period: 2 s
plugin_path: ['{}']
plant:
  plugin: tank_plant
  params: {}
{}
actuators:
  q: {{initial: {}}}
metrics:
  h_max_seen: {{kind: max, signal: h}}
)",
                                                   std::filesystem::relative(test_plugin_dir(), tmp.path()).string(), plant_params, initial, q));
  write_file(tmp.path() / "feed.yaml", fmt::format(R"(architecture: feed
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      q:
        - init: {}
)",
                                                   q));
  return tmp.path();
}

CommandResult run_tank(const std::filesystem::path& dir, const std::string& out) {
  return run_cli(fmt::format("run {} {} --out {} -q", (dir / "tank.yaml").string(), (dir / "feed.yaml").string(),
                             (dir / out).string()));
}

}  // namespace

TEST_CASE("a solved steady state is judged per state and within the bounds the plant declares") {
  TempDir tmp("init-tank");
  // q = 0.05, k = 0.1: h = (q / k)^2 = 0.25 m, inside [0, 2].
  auto dir = write_tank_run(tmp, "{k: 0.1}", "", 0.05);
  auto r = run_tank(dir, "ok");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(dir / "ok" / "trajectory.csv");
  CHECK(cell(rows, 1, "h") == Approx(0.25).epsilon(1e-12));
  const auto manifest = nlohmann::json::parse(read_file(dir / "ok" / "manifest.json"));
  CHECK(manifest.at("initial_state").at("h").get<double>() == Approx(0.25).epsilon(1e-12));

  // q = 0.5: the steady state h = 25 m overflows the 2 m tank. Refused, located, nothing run.
  dir = write_tank_run(tmp, "{k: 0.1}", "", 0.5);
  r = run_tank(dir, "overflow");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("tank.yaml:5:1: plant: the steady state of plant 'tank_plant' has h = 25 m, "
                                       "above its maximum 2 m; give the initial state under plant.initial"));
  CHECK_FALSE(std::filesystem::exists(dir / "overflow"));
  // Given, it is used as it is, and the tank is not solved at all.
  dir = write_tank_run(tmp, "{k: 0.1}", "  initial: {h: 1.5}", 0.5);
  r = run_tank(dir, "given");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(cell(read_csv(dir / "given" / "trajectory.csv"), 1, "h") == 1.5);
}

TEST_CASE("a pure integrator needs its state given, and runs when it is") {
  TempDir tmp("init-integrator");
  auto dir = write_tank_run(tmp, "{k: 0}", "", 0.01);
  auto r = run_tank(dir, "none");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("plant: plant 'tank_plant' has no steady state to solve for; give h under plant.initial"));
  dir = write_tank_run(tmp, "{k: 0}", "  initial: steady_state", 0.01);
  r = run_tank(dir, "asked");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("plant.initial: plant 'tank_plant' has no steady state to solve for"));
  dir = write_tank_run(tmp, "{k: 0}", "  initial: {h: 1}", 0.01);
  r = run_tank(dir, "given");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto rows = read_csv(dir / "given" / "trajectory.csv");
  CHECK(cell(rows, 1, "h") == 1);
  CHECK(cell(rows, rows.size() - 1, "h") == Approx(1 + 0.01 * 18).epsilon(1e-9));  // filled at 0.01 m/s for 18 s
}

TEST_CASE("a key describe() may not have is refused, not ignored") {
  TempDir tmp("init-describe");
  const auto dir = write_tank_run(tmp, "{k: 0.1, bad_describe: true}", "", 0.05);
  const auto r = run_tank(dir, "bad");
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.output, Catch::Contains("plant 'tank_plant' state 'h': unknown key 'initial' in describe()"));
}
