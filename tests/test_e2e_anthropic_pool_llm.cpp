// The anthropic backend's endpoint pools and the campaign-wide budget of
// requests in flight, through the real CLI: sweeps of llm_mas_b on Case IIB
// against the loopback test server speaking the Messages API, which answers
// as a faithful model would and counts the most requests it had in flight
// at once. Uncapped, with a budget of one and against a pool of two the
// campaign gives the same metrics and outputs; the budget holds across the
// sweep's worker processes; each cassette line names the endpoint that
// answered, the wait for its slot and the prompt's tokens, none of them in
// the request's hash; a pool endpoint stopped mid-sweep loses no run; bad
// pool settings are one located line.
#include <catch2/catch.hpp>


#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "llm_answers.hpp"
#include "llm_test_server.hpp"
#include "pool_campaign.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr const char* kKeyVar = "ARCMAS_TEST_ANTHROPIC_KEY";

/** The anthropic backend (YAML flow mapping) with @p where: its endpoints
 *  and budget. The key comes from the environment, as a user's would. */
std::string backend(const std::string& where) {
  ::setenv(kKeyVar, "test-key-not-secret", 1);
  return fmt::format("{{plugin: anthropic, model: m, retries: 0, api_key_env: {}, {}}}", kKeyVar, where);
}

fs::path write_campaign(const fs::path& dir, const std::string& backend_yaml) {
  return write_pool_campaign(dir, "anthropic_pool", backend_yaml);
}

CommandResult sweep(const fs::path& campaign, const fs::path& out) { return sweep_two_jobs(campaign, out); }

/** The call lines of every run's cassette, in plan order. */
std::vector<std::vector<json>> calls_of(const fs::path& sweep) {
  std::vector<std::vector<json>> out;
  for (const auto& id : plan_run_ids(sweep)) {
    out.emplace_back();
    std::istringstream in(read_file(sweep / "runs" / id / "llm" / "calls.jsonl"));
    std::string line;
    while (std::getline(in, line)) {
      json j = json::parse(line);
      if (j.contains("request_hash")) out.back().push_back(std::move(j));
    }
  }
  return out;
}

/** (t, agent, request hash) of each call: what identifies a request. */
std::vector<std::tuple<double, std::string, std::string>> requests_of(const std::vector<json>& calls) {
  std::vector<std::tuple<double, std::string, std::string>> out;
  for (const auto& c : calls) out.emplace_back(c.at("t"), c.at("agent"), c.at("request_hash"));
  return out;
}

}  // namespace

TEST_CASE("anthropic uncapped, with a budget of one and with a pool of two: the same runs, the endpoint outside the hash",
          "[e2e][llm][broker]") {
  TempDir tmp("anthropic-pool");
  LlmTestServer uncapped, capped, pool_a, pool_b;
  for (auto* s : {&uncapped, &capped, &pool_a, &pool_b}) serve_faithfully(*s);

  const auto r0 = sweep(write_campaign(tmp.path() / "0", backend("base_url: '" + uncapped.base_url() + "'")),
                        tmp.path() / "uncapped");
  INFO(r0.output);
  REQUIRE(r0.exit_code == 0);
  const auto r1 = sweep(
      write_campaign(tmp.path() / "1", backend("base_url: '" + capped.base_url() + "', max_in_flight: 1")),
      tmp.path() / "capped");
  INFO(r1.output);
  REQUIRE(r1.exit_code == 0);
  const auto r2 = sweep(write_campaign(tmp.path() / "2", backend(fmt::format("endpoints: [{{base_url: '{}'}}, {{base_url: '{}'}}]",
                                                                             pool_a.base_url(), pool_b.base_url()))),
                        tmp.path() / "pool");
  INFO(r2.output);
  REQUIRE(r2.exit_code == 0);

  // 4 runs x 10 polls x 6 agents, every one sent to the Messages endpoint.
  CHECK(uncapped.request_count() == 240);
  CHECK(capped.request_count() == 240);
  CHECK(pool_a.request_count() + pool_b.request_count() == 240);
  CHECK(capped.last_request().path == "/v1/messages");

  // Two workers of six agents overlap at an uncapped server; the budget of
  // one holds across both worker processes.
  CHECK(uncapped.max_concurrency() > 1);
  CHECK(capped.max_concurrency() == 1);
  CHECK_THAT(r1.output, Catch::Contains("requests to " + capped.base_url() + ": 240 (1 slot), at most 1 in flight"));

  const auto calls0 = calls_of(tmp.path() / "uncapped"), calls1 = calls_of(tmp.path() / "capped"),
             calls2 = calls_of(tmp.path() / "pool");
  REQUIRE(calls0.size() == 4);
  REQUIRE(calls1.size() == 4);
  REQUIRE(calls2.size() == 4);
  std::map<std::string, std::size_t> by_endpoint;
  std::size_t waited = 0;
  for (std::size_t run = 0; run < 4; ++run) {
    REQUIRE(calls0[run].size() == 60);
    // The cassette records who answered and the wait for the slot; the
    // request's hash, which replay keys on, is the same whoever answered.
    CHECK(requests_of(calls0[run]) == requests_of(calls1[run]));
    CHECK(requests_of(calls0[run]) == requests_of(calls2[run]));
    for (const auto& c : calls0[run]) CHECK(c.at("endpoint") == uncapped.base_url());
    for (const auto& c : calls1[run]) {
      CHECK(c.at("status") == "ok");
      CHECK(c.at("endpoint") == capped.base_url());
      CHECK(c.at("queue_wait_s").get<double>() >= 0.0);
      if (c.at("queue_wait_s").get<double>() > 0.005) ++waited;
      // The stand-in's usage: 10 input tokens, no cache counts.
      CHECK(c.at("prompt_tokens") == 10);
      CHECK_FALSE(c.contains("cached_tokens"));
      CHECK_FALSE(c.at("request").contains("endpoint"));
    }
    for (const auto& c : calls2[run]) ++by_endpoint[c.at("endpoint").get<std::string>()];
  }
  // With one slot for two workers of six agents, requests queued for it.
  CHECK(waited > 0);
  // The pool shares the requests out, within 60/40, and each line names
  // the server that answered it.
  CHECK(by_endpoint.size() == 2);
  CHECK(by_endpoint[pool_a.base_url()] == pool_a.request_count());
  CHECK(by_endpoint[pool_b.base_url()] == pool_b.request_count());
  CHECK(pool_a.request_count() >= 96);
  CHECK(pool_b.request_count() >= 96);

  // Metrics and every other output, but for the wall-clock facts of the cassette.
  const auto ids0 = plan_run_ids(tmp.path() / "uncapped"), ids1 = plan_run_ids(tmp.path() / "capped"),
             ids2 = plan_run_ids(tmp.path() / "pool");
  for (std::size_t i = 0; i < 4; ++i) {
    const auto m = read_file(tmp.path() / "uncapped" / "runs" / ids0[i] / "metrics.json");
    CHECK(m == read_file(tmp.path() / "capped" / "runs" / ids1[i] / "metrics.json"));
    CHECK(m == read_file(tmp.path() / "pool" / "runs" / ids2[i] / "metrics.json"));
    const auto a = run_outputs_without_latencies(tmp.path() / "uncapped" / "runs" / ids0[i]);
    CHECK(a == run_outputs_without_latencies(tmp.path() / "capped" / "runs" / ids1[i]));
    CHECK(a == run_outputs_without_latencies(tmp.path() / "pool" / "runs" / ids2[i]));
  }

  // A pool run replays from its cassette, with no server, byte for byte.
  const auto replay = run_cli(fmt::format("replay {} --out {} -q 2>&1", (tmp.path() / "pool" / "runs" / ids2[0]).string(),
                                          (tmp.path() / "replayed").string()));
  INFO(replay.output);
  CHECK(replay.exit_code == 0);
  CHECK(pool_a.request_count() + pool_b.request_count() == 240);
}

TEST_CASE("anthropic: a pool endpoint stopped in the middle of a sweep loses no run", "[e2e][llm][broker]") {
  TempDir tmp("anthropic-pool-stop");
  // A quarter of the campaign's calls answered by the pool, then one of its endpoints goes.
  const LostEndpointSweep lost = sweep_losing_an_endpoint(tmp.path(), "anthropic_pool", backend);

  // Every call has its answer, and the metrics are those of the run against
  // one server, but for llm_calls (the requests sent): those the stopped
  // endpoint dropped were sent again.
  const auto calls = calls_of(tmp.path() / "pool");
  std::size_t from_stopped = 0;
  for (const auto& run : calls)
    for (const auto& c : run) {
      CHECK(c.at("status") == "ok");
      from_stopped += c.at("endpoint") == lost.stopped_url;
    }
  CHECK(from_stopped <= lost.answered);
  check_pool_metrics_but_resent(tmp.path());
}

TEST_CASE("anthropic: bad pool settings are one located line and exit 2", "[e2e][llm]") {
  TempDir tmp("anthropic-pool-bad");
  LlmTestServer server;
  const std::string run = fmt::format("run {} {} --out {} -q --set duration=600 ", scenario("case_iib").string(),
                                      scenario("llm_mas_b").string(), (tmp.path() / "run").string());
  const std::string u = server.base_url();
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"base_url: []", "base_url"},
      {"base_url: ['" + u + "', '" + u + "/']", "base_url"},
      {"endpoints: [{base_url: '" + u + "', max_in_flight: 0}]", "endpoints[0].max_in_flight"},
      {"endpoints: [{url: '" + u + "'}]", "endpoints[0].url"},
      {"base_url: '" + u + "', endpoints: [{base_url: '" + u + "'}]", "endpoints"},
      {"base_url: '" + u + "', max_in_flight: 5000", "max_in_flight"},
      {"base_url: '" + u + "', max_queue_wait_s: 0", "max_queue_wait_s"},
      {"base_url: '" + u + "', endpoint_down_s: 7200", "endpoint_down_s"},
  };
  for (const auto& [where, key] : bad) {
    const auto r = run_cli(run + "--set \"llm_backends.operator=" + backend(where) + "\" 2>&1");
    INFO(where << "\n" << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::StartsWith("error: --set llm_backends.operator="));
    CHECK_THAT(r.output, Catch::Contains(": llm_backends.operator." + key));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  }
  CHECK(server.request_count() == 0);
  CHECK_FALSE(fs::exists(tmp.path() / "run" / "metrics.json"));
}
