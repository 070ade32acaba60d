// The campaign-wide budget of LLM requests and endpoint pools, through the
// real CLI: sweeps of llm_mas_b on Case IIB against the loopback test
// server, which answers as a faithful model would (from the prompt alone)
// and counts the most requests it had in flight at once. The same campaign
// uncapped, with a budget of one request in flight and against a pool of
// two servers gives byte-identical metrics; the budget holds across the
// sweep's worker processes; the pool shares the requests out; a pool
// server stopped in the middle of a sweep loses no run.
#include <catch2/catch.hpp>


#include <algorithm>
#include <chrono>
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


fs::path write_campaign(const fs::path& dir, const std::string& backend) {
  return write_pool_campaign(dir, "budget", backend);
}

std::string backend(const std::string& where) {
  return fmt::format("{{plugin: openai_compat, model: m, retries: 0, {}}}", where);
}

/** Each run's metrics.json, by run id. */
std::map<std::string, std::string> metrics_of(const fs::path& sweep) {
  std::map<std::string, std::string> out;
  // By plan index: the ids of two campaign files differ with their backends.
  const auto ids = plan_run_ids(sweep);
  for (std::size_t i = 0; i < ids.size(); ++i) out[std::to_string(i)] = read_file(sweep / "runs" / ids[i] / "metrics.json");
  return out;
}

/** How many calls each endpoint answered, from the runs' cassettes, and
 *  how many calls were not answered. */
struct Answered {
  std::map<std::string, std::size_t> by_endpoint;
  std::size_t errors{0};
};
Answered answered(const fs::path& sweep) {
  Answered a;
  for (const auto& id : plan_run_ids(sweep)) {
    std::istringstream in(read_file(sweep / "runs" / id / "llm" / "calls.jsonl"));
    std::string line;
    while (std::getline(in, line)) {
      const json j = json::parse(line);
      if (!j.contains("request_hash")) continue;  // a header line
      ++a.by_endpoint[j.value("endpoint", std::string("(none)"))];
      if (j.value("status", std::string()) != "ok") ++a.errors;
    }
  }
  return a;
}

CommandResult sweep(const fs::path& campaign, const fs::path& out, const std::string& extra = "") {
  return sweep_two_jobs(campaign, out, extra);
}

}  // namespace

TEST_CASE("uncapped, with a budget of one and with a pool of two: the same metrics", "[e2e][llm][broker]") {
  TempDir tmp("request-budget");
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
  const auto r2 = sweep(write_campaign(tmp.path() / "2", backend(fmt::format("base_url: ['{}', '{}']",
                                                                             pool_a.base_url(), pool_b.base_url()))),
                        tmp.path() / "pool");
  INFO(r2.output);
  REQUIRE(r2.exit_code == 0);

  // 4 runs x 10 polls x 6 agents, every one answered.
  CHECK(uncapped.request_count() == 240);
  CHECK(capped.request_count() == 240);
  CHECK(pool_a.request_count() + pool_b.request_count() == 240);

  // Two workers of six agents each overlap at an uncapped server; the
  // budget of one holds across both worker processes.
  CHECK(uncapped.max_concurrency() > 1);
  CHECK(capped.max_concurrency() == 1);
  // Each request waited for the one slot at least once in a while; the
  // sweep's summary says so, per endpoint.
  CHECK_THAT(r1.output, Catch::Contains("requests to " + capped.base_url() + ": 240 (1 slot), at most 1 in flight"));
  CHECK_THAT(r0.output, Catch::Contains("requests to " + uncapped.base_url() + ": 240 (no cap)"));

  // The pool shares the requests out, and each cassette line names the
  // server that answered.
  Answered pool = answered(tmp.path() / "pool");
  CHECK(pool.errors == 0);
  CHECK(pool.by_endpoint[pool_a.base_url()] == pool_a.request_count());
  CHECK(pool.by_endpoint[pool_b.base_url()] == pool_b.request_count());
  CHECK(pool_a.request_count() >= 96);  // within 60/40
  CHECK(pool_b.request_count() >= 96);

  const auto m0 = metrics_of(tmp.path() / "uncapped");
  REQUIRE(m0.size() == 4);
  CHECK(m0 == metrics_of(tmp.path() / "capped"));
  CHECK(m0 == metrics_of(tmp.path() / "pool"));
  // And every other output, but for the wall-clock facts of the cassette.
  const auto ids0 = plan_run_ids(tmp.path() / "uncapped"), ids1 = plan_run_ids(tmp.path() / "capped"),
             ids2 = plan_run_ids(tmp.path() / "pool");
  REQUIRE(ids0.size() == 4);
  for (std::size_t i = 0; i < ids0.size(); ++i) {
    const auto a = run_outputs_without_latencies(tmp.path() / "uncapped" / "runs" / ids0[i]);
    CHECK(a == run_outputs_without_latencies(tmp.path() / "capped" / "runs" / ids1[i]));
    CHECK(a == run_outputs_without_latencies(tmp.path() / "pool" / "runs" / ids2[i]));
  }
}

TEST_CASE("a pool server stopped in the middle of a sweep loses no run", "[e2e][llm][broker]") {
  TempDir tmp("request-pool-stop");
  // A quarter of the campaign's calls answered by the pool, then one of its servers goes.
  const LostEndpointSweep lost = sweep_losing_an_endpoint(tmp.path(), "budget", backend);

  // No fall-through: every call has its answer, and the metrics are those
  // of the run against one server, but for llm_calls, the requests sent:
  // those the stopped server dropped were sent again.
  Answered pool = answered(tmp.path() / "pool");
  CHECK(pool.errors == 0);
  CHECK(pool.by_endpoint[lost.stopped_url] <= lost.answered);
  const double resent = check_pool_metrics_but_resent(tmp.path());
  WARN(resent << " requests sent again after the pool server stopped");
}

TEST_CASE("a run alone keeps its own budget, and bad pool settings are located bad input", "[e2e][llm][broker]") {
  TempDir tmp("request-budget-alone");
  LlmTestServer server;
  serve_faithfully(server);
  const std::string run = fmt::format("run {} {} --out {} -q --set duration=600 ", scenario("case_iib").string(),
                                      scenario("llm_mas_b").string(), (tmp.path() / "run").string());
  SECTION("max_in_flight holds within the run") {
    const auto r = run_cli(run + "--set \"llm_backends.operator=" +
                           backend("base_url: '" + server.base_url() + "', max_in_flight: 2") + "\" 2>&1");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(server.request_count() == 60);
    CHECK(server.max_concurrency() == 2);
  }
  SECTION("bad pools") {
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"base_url: []", "base_url"},
        {"base_url: ['" + server.base_url() + "', '" + server.base_url() + "']", "base_url"},
        {"endpoints: [{base_url: '" + server.base_url() + "', max_in_flight: 0}]", "endpoints[0].max_in_flight"},
        {"endpoints: [{url: '" + server.base_url() + "'}]", "endpoints[0].url"},
        {"base_url: '" + server.base_url() + "', endpoints: [{base_url: '" + server.base_url() + "'}]", "endpoints"},
        {"base_url: '" + server.base_url() + "', max_queue_wait_s: 0", "max_queue_wait_s"},
        {"base_url: '" + server.base_url() + "', endpoint_down_s: 7200", "endpoint_down_s"},
    };
    for (const auto& [where, key] : bad) {
      const auto r = run_cli(run + "--set \"llm_backends.operator=" + backend(where) + "\" 2>&1");
      INFO(where << "\n" << r.output);
      CHECK(r.exit_code == 2);
      // One line, located at the --set argument and the key at fault.
      CHECK_THAT(r.output, Catch::StartsWith("error: --set llm_backends.operator="));
      CHECK_THAT(r.output, Catch::Contains(": llm_backends.operator." + key));
      CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
      CHECK(server.request_count() == 0);
    }
  }
}
