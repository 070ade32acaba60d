// End-to-end: the supervisory tier through the real CLI, on the
// architecture files as they are (the smart orchestrator smart_chain).
// LlmTestServer is a loopback stand-in for an Anthropic or OpenAI-compatible
// server (no model behind it); `emulated` is the offline stand-in backend.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arcmas/toolkit/regime_rules.hpp"
#include "config/document.hpp"
#include "llm_test_server.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
using nlohmann::json;

namespace {

std::vector<json> jsonl(const std::filesystem::path& p) {
  std::vector<json> out;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

CommandResult run(const std::filesystem::path& out, const std::string& arch, const std::string& extra) {
  return run_cli(fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(), scenario(arch).string(),
                             out.string(), extra));
}

std::filesystem::path run_ok(const std::filesystem::path& out, const std::string& arch, const std::string& extra = "") {
  const auto r = run(out, arch, extra);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

std::string supervisor_backend(const std::string& flow_map) {
  return "--set 'llm_backends.supervisor=" + flow_map + "'";
}

}  // namespace

TEST_CASE("Case IIB: the supervisor ticks 124 times, at t = 0, 600, ..., 73 800 s, operators at their own period") {
  TempDir tmp("e2e-sup-ticks");
  const auto out = run_ok(tmp.path() / "run", "smart_mas_scheduled");
  const auto ticks = jsonl(out / "supervisor.jsonl");
  REQUIRE(ticks.size() == 124);
  for (std::size_t k = 0; k < ticks.size(); ++k) CHECK(ticks[k].at("t").get<double>() == 600.0 * static_cast<double>(k));
  CHECK(ticks.back().at("t") == 73800.0);
  const auto m = read_metrics(out);
  CHECK(m.at("supervisor_ticks") == 124);
  CHECK(m.at("supervisor_accepted") == 124);
  CHECK(m.at("supervisor_rejected") == 0);
  // Operators poll every operator_period (60 s): 74 000 / 60 -> 1234 polls.
  const auto polls = jsonl(out / "agents" / "tc_5.jsonl");
  CHECK(polls.size() == 1234);
  CHECK(polls[1].at("t") == 60.0);
  // The snapshot holds no operator's rationale, and is what the schema says
  // (the host checks each against it under ARCMAS_CHECK_CONTEXT=1).
  for (const auto& t : ticks) CHECK(t.at("snapshot").dump().find("rationale") == std::string::npos);
  const auto& a = ticks[3].at("snapshot").at("agents");
  CHECK(a.size() == 6);
  CHECK(a[4].at("name") == "cc_3000");
  CHECK(a[4].at("cv") == "C");
  CHECK(a[4].at("priority") == 4);
  CHECK(a[4].at("selector") == "max");
  // After an accepted answer the parameters in force are the table's row.
  const auto& first = ticks[0];
  CHECK(first.at("outcome") == "accepted");
  CHECK(first.at("parameters") == first.at("answer").at("parameters"));
}

TEST_CASE("the emulated supervisor equals the scheduled one on the same rules and table") {
  // The architecture files of C carry the same classification.
  const auto c = arcmas::load_yaml_file(scenario("llm_mas_c"));
  const auto s = arcmas::load_yaml_file(scenario("smart_mas_scheduled"));
  const auto r = arcmas::load_yaml_file(scenario("smart_mas_rule"));
  CHECK(c.json.at("supervisor").at("params").at("classification") ==
        s.json.at("supervisor").at("params").at("classification"));
  CHECK(r.json.at("supervisor").at("params").at("classification") ==
        s.json.at("supervisor").at("params").at("classification"));
  TempDir tmp("e2e-sup-equal");
  const auto llm = run_ok(tmp.path() / "c", "llm_mas_c", "--set duration=8h");
  const auto sch = run_ok(tmp.path() / "s", "smart_mas_scheduled", "--set duration=8h");
  CHECK(read_file(llm / "trajectory.csv") == read_file(sch / "trajectory.csv"));
  const auto a = jsonl(llm / "supervisor.jsonl"), b = jsonl(sch / "supervisor.jsonl");
  REQUIRE(a.size() == 48);
  REQUIRE(a.size() == b.size());
  std::set<std::string> regimes;
  for (std::size_t k = 0; k < a.size(); ++k) {
    CHECK(a[k].at("snapshot") == b[k].at("snapshot"));
    CHECK(a[k].at("regime") == b[k].at("regime"));
    CHECK(a[k].at("parameters") == b[k].at("parameters"));
    CHECK(a[k].at("answer").at("rationale").get<std::string>().rfind("[emulated] ", 0) == 0);
    regimes.insert(a[k].at("regime").get<std::string>());
  }
  CHECK(regimes.size() >= 3);  // not one regime all along
  CHECK(read_metrics(llm).at("supervisor_llm_calls") == 48);
}

TEST_CASE("out-of-bounds and malformed supervisor answers are rejected, logged, and the run goes on") {
  LlmTestServer server;
  const std::string good = R"({"mode":"cold","dwell_s":30,"k_trend_T":300,"k_trend_C":0,"rationale":"test stand-in"})";
  server.set_default(LlmBehaviour::valid(good));
  server.push(LlmBehaviour::valid(good));  // t = 0: accepted
  server.push(LlmBehaviour::valid(R"({"mode":"cold","dwell_s":5,"k_trend_T":300,"k_trend_C":0,"rationale":"x"})"));
  server.push(LlmBehaviour::valid(R"({"mode":"cold","dwell_s":30,"k_trend_T":900,"k_trend_C":0,"rationale":"x"})"));
  server.push(LlmBehaviour::malformed());
  server.push(LlmBehaviour::valid(R"({"mode":"freezing","dwell_s":30,"k_trend_T":3,"k_trend_C":0,"rationale":"x"})"));
  server.push(LlmBehaviour::http_500());
  TempDir tmp("e2e-sup-reject");
  const auto out = run_ok(tmp.path() / "run", "llm_mas_c",
                          "--set duration=1h " +
                              supervisor_backend(fmt::format("{{plugin: openai_compat, base_url: '{}', model: m, retries: 0}}",
                                                             server.base_url())));
  const auto ticks = jsonl(out / "supervisor.jsonl");
  REQUIRE(ticks.size() == 6);
  const json kept = {{"dwell_s", 30.0}, {"k_trend_C", 0.0}, {"k_trend_T", 300.0}};
  CHECK(ticks[0].at("outcome") == "accepted");
  CHECK(ticks[1].at("outcome") == "rejected");  // dwell_s below its bound: the orchestrator refuses
  CHECK_THAT(ticks[1].at("reason").get<std::string>(), Catch::Contains("dwell_s"));
  CHECK(ticks[2].at("outcome") == "rejected");  // k_trend_T above its bound
  CHECK_THAT(ticks[2].at("reason").get<std::string>(), Catch::Contains("k_trend_T"));
  CHECK(ticks[3].at("outcome") == "kept");  // not JSON: a fall-through
  CHECK(ticks[3].at("detail").at("fallback_reason") == "malformed");
  CHECK(ticks[4].at("outcome") == "kept");  // an undeclared regime
  CHECK(ticks[4].at("detail").at("fallback_reason") == "schema");
  CHECK(ticks[5].at("outcome") == "kept");  // HTTP 500
  for (const auto& t : ticks) {
    CHECK(t.at("parameters") == kept);  // the first accepted answer stays in force
    CHECK(t.at("regime") == "cold");
  }
  const auto m = read_metrics(out);
  CHECK(m.at("supervisor_rejected") == 2);
  CHECK(m.at("supervisor_fallthroughs") == 3);
  CHECK(m.at("supervisor_accepted") == 1);
}

TEST_CASE("anthropic as the supervisor's backend: forced tool, cached static prompt, byte-identical replay") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::valid(
      R"({"mode":"nominal","dwell_s":60,"k_trend_T":100,"k_trend_C":100,"rationale":"test stand-in"})"));
  server.push(LlmBehaviour::malformed());
  ::setenv("ARCMAS_TEST_ANTHROPIC_KEY", "test-key-not-secret", 1);
  TempDir tmp("e2e-sup-anthropic");
  const auto live = run_ok(tmp.path() / "live", "llm_mas_c",
                           "--set duration=1h " +
                               supervisor_backend(fmt::format("{{plugin: anthropic, base_url: '{}', model: test-stand-in, "
                                                              "retries: 0, api_key_env: ARCMAS_TEST_ANTHROPIC_KEY}}",
                                                              server.base_url())));
  REQUIRE(server.request_count() == 6);  // the operators use the emulated backend
  const auto requests = server.requests();
  for (const auto& r : requests) {
    const json sent = r.json();
    CHECK(sent.at("tool_choice").at("type") == "tool");
    CHECK(sent.at("tool_choice").at("name") == "supervisor_output");
    CHECK(sent.at("tools").at(0).at("input_schema").at("properties").at("dwell_s").at("type") == "integer");
    CHECK(sent.at("system").at(0).at("cache_control").at("type") == "ephemeral");
    // The static part is the same bytes at every tick.
    CHECK(sent.at("system") == requests[0].json().at("system"));
  }
  CHECK(read_metrics(live).at("supervisor_fallthroughs") == 1);
  const auto cassette = live / "llm" / "calls.jsonl";
  const auto replayed = run_ok(tmp.path() / "replayed", "llm_mas_c",
                               "--set duration=1h " +
                                   supervisor_backend(fmt::format("{{plugin: replay, cassette: '{}'}}", cassette.string())));
  CHECK(server.request_count() == 6);
  CHECK(read_file(live / "supervisor.jsonl") == read_file(replayed / "supervisor.jsonl"));
  CHECK(read_file(live / "trajectory.csv") == read_file(replayed / "trajectory.csv"));
}

TEST_CASE("a supervisor needs an orchestrator with tunables, and bad supervisor input is located") {
  TempDir tmp("e2e-sup-errors");
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set 'supervisor={{plugin: scheduled_supervisor}}'",
                               scenario("case_iib").string(), scenario("llm_mas_b").string(), (tmp.path() / "a").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("supervisor.plugin: a supervisor needs an orchestrator with tunables; "
                                       "'selector_chain' declares none"));
  r = run(tmp.path() / "b", "smart_mas_scheduled", "--set supervisor.params.classification.table.cold.dwell_s=5");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("supervisor.params.classification.table.cold.dwell_s: expected a number in [10, 600], got 5"));
  r = run(tmp.path() / "c", "smart_mas_scheduled", "--set supervisory_period=7");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("supervisory_period: must be a multiple of the sample period"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "a"));
}
