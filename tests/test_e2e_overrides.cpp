// End-to-end: --set reaches an agent by its name and every agent with "*",
// in run and in validate, on Architecture B (llm operators, the emulated
// stand-in backend) over Case IIB. A name and the index it stands for give
// the same run, byte for byte.
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {

const std::string kShort = "--set 'duration=20 min'";

std::string files() {
  return fmt::format("{} {}", scenario("case_iib").string(), scenario("llm_mas_b").string());
}

std::filesystem::path run_ok(const std::string& name, const std::string& sets) {
  const auto out = binary_dir() / "test-tmp" / "e2e_overrides" / name;
  std::filesystem::remove_all(out);
  const auto r = run_cli(fmt::format("run {} --out {} -q {} {}", files(), out.string(), kShort, sets));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

json agents_of(const std::filesystem::path& run) {
  return json::parse(read_file(run / "manifest.json")).at("config").at("agents");
}

}  // namespace

TEST_CASE("overrides: agents.<name> gives the same run as the agent's index") {
  // cc_1000 is the second agent of llm_mas_b.yaml.
  const auto by_name = run_ok("by_name", "--set agents.cc_1000.params.pb=50");
  const auto by_index = run_ok("by_index", "--set agents.1.params.pb=50");
  const auto plain = run_ok("plain", "");
  CHECK(agents_of(by_name).at(1).at("params").at("pb") == 50);
  CHECK(agents_of(plain).at(1).at("params").at("pb") == 100);
  CHECK(agents_of(by_name).at(0).at("params").at("pb") == 1);  // tc_5 untouched
  CHECK(read_file(by_name / "metrics.json") == read_file(by_index / "metrics.json"));
  CHECK(read_file(by_name / "agents" / "cc_1000.jsonl") == read_file(by_index / "agents" / "cc_1000.jsonl"));
  // A proportional band of 50 instead of 100 ppm moves cc_1000's requests.
  CHECK(read_file(by_name / "agents" / "cc_1000.jsonl") != read_file(plain / "agents" / "cc_1000.jsonl"));
}

TEST_CASE("overrides: agents.* gives every agent the value") {
  const auto all = run_ok("all", "--set 'agents.*.params.rate_max=0.5'");
  const json agents = agents_of(all);
  REQUIRE(agents.size() == 6);
  for (const auto& a : agents) CHECK(a.at("params").at("rate_max") == 0.5);
  const auto plain = run_ok("plain_rate", "");
  for (const auto& a : agents_of(plain)) CHECK(a.at("params").at("rate_max") == 10);
  // The slower slew shows in the requests (none of which wins the MV in
  // these first minutes, so the trajectory itself stays the same).
  CHECK(read_file(all / "agents" / "cc_1000.jsonl") != read_file(plain / "agents" / "cc_1000.jsonl"));
}

TEST_CASE("overrides: validate --set checks the run as run would, names and wildcards included") {
  auto r = run_cli(fmt::format("validate {} --set agents.tc_5.params.pb=2 --set 'agents.*.params.rate_max=5'", files()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Contains(": ok"));

  // What run refuses, validate --set refuses with the same line.
  const std::string bad = "--set agents.tc_7.params.pb=2";
  r = run_cli(fmt::format("validate {} {}", files(), bad));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("--set agents.tc_7.params.pb=2: 'agents' has no item named 'tc_7'; expected an "
                                "index or one of tc_5, cc_1000, tc_20, tc_0, cc_3000, tc_heater"));
  const auto out = binary_dir() / "test-tmp" / "e2e_overrides" / "refused";
  std::filesystem::remove_all(out);
  const auto ran = run_cli(fmt::format("run {} --out {} -q {}", files(), out.string(), bad));
  CHECK(ran.exit_code == 2);
  CHECK_THAT(ran.output, Contains("'agents' has no item named 'tc_7'"));
  CHECK_FALSE(std::filesystem::exists(out));

  // A value the plugin's schema refuses, reached by name.
  r = run_cli(fmt::format("validate {} --set agents.tc_5.params.pb=-1", files()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("agents[0].params.pb"));

  // One file: the override applies to it alone.
  r = run_cli(fmt::format("validate {} --set 'duration=ten'", scenario("case_iib").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("--set duration=ten"));

  // A campaign takes no --set.
  r = run_cli(fmt::format("validate {} --set duration=60",
                          (source_dir() / "scenarios" / "cowbarn" / "campaigns" / "case_iib_seeds.yaml").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("--set and --seed apply to one run"));
}
