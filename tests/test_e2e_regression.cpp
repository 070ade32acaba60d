// Regression guard: the outputs of the three reference scenarios under the
// four shipped architectures hash to the values recorded in
// tests/regression/<scenario>.json. A change that alters output bytes on
// purpose regenerates them (ARCMAS_UPDATE_HASHES=1 ctest -R regression) in a
// commit whose message says why.
//
// Hashed: trajectory.csv, metrics.json, orchestrator.jsonl and every
// agents/*.jsonl. Not hashed: the manifest (wall-clock section, plugin file
// hashes) and llm/calls.jsonl (latencies). In the agents' logs the value of
// "request_hash" is blanked before hashing: it is the hash of the whole
// canonical request, whose bytes may gain fields without any output moving.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <regex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/sha256.hpp"
#include "test_support.hpp"

using namespace arcmas::test;

namespace {

const char* const kArchitectures[] = {"arc", "arc_mas", "rule_mas", "llm_mas_b"};

std::string normalised(const std::string& name, const std::string& text) {
  if (name.rfind("agents/", 0) != 0) return text;
  static const std::regex hash("\"request_hash\":\"[0-9a-f]*\"");
  return std::regex_replace(text, hash, "\"request_hash\":\"\"");
}

nlohmann::json output_hashes(const std::filesystem::path& run) {
  nlohmann::json out = nlohmann::json::object();
  std::vector<std::string> names = {"trajectory.csv", "metrics.json", "orchestrator.jsonl"};
  if (std::filesystem::exists(run / "agents"))
    for (const auto& e : std::filesystem::directory_iterator(run / "agents"))
      names.push_back("agents/" + e.path().filename().string());
  for (const auto& n : names) {
    if (!std::filesystem::exists(run / n)) continue;
    out[n] = arcmas::sha256_hex(normalised(n, read_file(run / n)));
  }
  return out;
}

void check_scenario(const std::string& scenario_name) {
  TempDir tmp("e2e-regression-" + scenario_name);
  nlohmann::json now = nlohmann::json::object();
  for (const char* arch : kArchitectures) {
    const auto out = tmp.path() / arch;
    auto r = run_cli(fmt::format("run {} {} --out {} -q", scenario(scenario_name).string(),
                                 scenario(arch).string(), out.string()));
    INFO(scenario_name << " x " << arch << ": " << r.output);
    REQUIRE(r.exit_code == 0);
    now[arch] = output_hashes(out);
    CHECK(now[arch].contains("trajectory.csv"));
    CHECK(now[arch].contains("metrics.json"));
  }
  const auto file = source_dir() / "tests" / "regression" / (scenario_name + ".json");
  if (const char* update = std::getenv("ARCMAS_UPDATE_HASHES"); update && *update) {
    std::filesystem::create_directories(file.parent_path());
    write_file(file, now.dump(2) + "\n");
    WARN("regenerated " << file.string());
    return;
  }
  const auto recorded = nlohmann::json::parse(read_file(file));
  for (const char* arch : kArchitectures) {
    INFO(scenario_name << " x " << arch);
    REQUIRE(recorded.contains(arch));
    for (const auto& [name, hash] : recorded.at(arch).items()) {
      INFO("file " << name);
      REQUIRE(now.at(arch).contains(name));
      CHECK(now.at(arch).at(name) == hash);
    }
    CHECK(now.at(arch).size() == recorded.at(arch).size());
  }
}

}  // namespace

TEST_CASE("case_iib outputs match the recorded hashes") { check_scenario("case_iib"); }
TEST_CASE("mixed_4day outputs match the recorded hashes") { check_scenario("mixed_4day"); }
TEST_CASE("harsh_day outputs match the recorded hashes") { check_scenario("harsh_day"); }
