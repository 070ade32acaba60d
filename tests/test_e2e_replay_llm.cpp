// arcmas replay of llm_mas_b recorded against the loopback test server (a
// stand-in for a model server): byte for byte, without the server.
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "llm_answers.hpp"
#include "llm_test_server.hpp"
#include "test_support.hpp"

using namespace arcmas::test;

TEST_CASE("replay of llm_mas_b recorded against the loopback server is byte-identical, server gone") {
  TempDir tmp("replay-llm");
  const auto run = tmp.path() / "run";
  {
    LlmTestServer server;
    server.set_default(LlmBehaviour::computed(faithful_answer));
    const auto r = run_cli(fmt::format(
        "run {} {} --out {} -q --set duration=1h --set 'llm_backends.operator={{plugin: openai_compat, base_url: "
        "\"{}\", model: test-stand-in}}'",
        scenario("case_iib").string(), scenario("llm_mas_b").string(), run.string(), server.base_url()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(server.request_count() == 6 * 60);
  }
  const auto r = run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));
  CHECK(run_outputs(run, true) == run_outputs(tmp.path() / "again", true));
  CHECK_THAT(read_file(run / "agents" / "tc_5.jsonl"), Catch::Contains("test stand-in"));
  // The router answered from the cassette: each new line names the plugin
  // that answered the recorded call, so the cassettes differ only in the
  // wall-clock latency_s.
  CHECK(run_outputs(run) == run_outputs(tmp.path() / "again"));
  // The replay's manifest: the backend's entry is the recorded run's, with
  // the cassette it was answered from; no plugin file was loaded for it.
  const auto recorded = nlohmann::json::parse(read_file(run / "manifest.json"));
  const auto replayed = nlohmann::json::parse(read_file(tmp.path() / "again" / "manifest.json"));
  nlohmann::json then, now;
  for (const auto& p : recorded["plugins"])
    if (p["role"] == "llm:operator") then = p;
  for (const auto& p : replayed["plugins"])
    if (p["role"] == "llm:operator") now = p;
  REQUIRE(now.is_object());
  CHECK(now["plugin"] == "openai_compat");
  CHECK(now["replayed_from"] == std::filesystem::absolute(run / "llm" / "calls.jsonl").lexically_normal().string());
  now.erase("replayed_from");
  CHECK(now == then);
}
