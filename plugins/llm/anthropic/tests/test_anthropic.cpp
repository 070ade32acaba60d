// anthropic against the loopback test stand-in server (never the real API).
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <thread>
#include <vector>

#include "anthropic.hpp"
#include "anthropic_schema.hpp"
#include "llm_test_server.hpp"

using arcmas::plugins::AnthropicBackend;
using arcmas::test::LlmBehaviour;
using arcmas::test::LlmTestServer;
using arcmas::test::RefusedPort;
using nlohmann::json;
using namespace std::chrono_literals;
namespace sdk = arcmas::sdk;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kKeyVar = "ARCMAS_TEST_ANTHROPIC_KEY";

json operator_request(double timeout_s = -1) {
  json schema = {{"type", "object"},
                 {"properties",
                  {{"mode", {{"enum", {"IDLE", "ACTIVE", "SATURATED"}}}},
                   {"intensity", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
                   {"rationale", {{"type", "string"}}}}},
                 {"required", {"mode", "intensity", "rationale"}}};
  json r = {{"messages",
             {{{"role", "system"}, {"content", "You operate a fan stage."}},
              {{"role", "user"}, {"content", "Rules: ..."}},
              {{"role", "assistant"}, {"content", "Understood."}},
              {{"role", "user"}, {"content", "  recommended mode (from rule)  : ACTIVE\n"}}}},
            {"schema", schema},
            {"schema_name", "operator_output"},
            {"max_tokens", 200}};
  if (timeout_s >= 0) r["timeout_s"] = timeout_s;
  return r;
}

AnthropicBackend make(json params) {
  ::setenv(kKeyVar, "ak-test-456", 1);
  if (!params.contains("api_key_env")) params["api_key_env"] = kKeyVar;
  sdk::Host host(nullptr);
  return AnthropicBackend(sdk::Params(params), sdk::Context(json{{"name", "cloud"}, {"seed", 9}}),
                          host);
}

json params_for(const LlmTestServer& s, json extra = json::object()) {
  json p = {{"base_url", s.base_url()}, {"model", "claude-test"}, {"backoff_s", 0.01}};
  for (auto& [k, v] : extra.items()) p[k] = v;
  return p;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

TEST_CASE("the tool_use input is returned as the answer text") {
  LlmTestServer server;
  server.push(LlmBehaviour::valid(R"({"mode":"IDLE","intensity":0,"rationale":"ok"})"));
  auto r = make(params_for(server)).complete(operator_request().dump());
  REQUIRE(r.ok);
  CHECK(json::parse(r.text) == json::parse(R"({"mode":"IDLE","intensity":0,"rationale":"ok"})"));
  CHECK(r.attempts == 1);
  CHECK(server.last_request().path == "/v1/messages");
}

TEST_CASE("a malformed answer is returned as-is and not retried") {
  LlmTestServer server;
  server.push(LlmBehaviour::malformed());
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK(r.ok);
  CHECK(r.text == R"({"mode": "ACT)");
  CHECK(server.request_count() == 1);
}

TEST_CASE("a schema-violating answer is returned as-is and not retried") {
  LlmTestServer server;
  server.push(LlmBehaviour::schema_violation());
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK(r.ok);
  CHECK(json::parse(r.text) == json{{"mode", "HIGH"}, {"intensity", 3}});
  CHECK(server.request_count() == 1);
}

TEST_CASE("HTTP 500 then a valid answer is retried") {
  LlmTestServer server;
  server.push(LlmBehaviour::http_500());
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK(r.ok);
  CHECK(r.attempts == 2);
}

TEST_CASE("HTTP 429 and 529 (overloaded) are retried") {
  LlmTestServer server;
  server.push(LlmBehaviour::http_429());
  server.push(LlmBehaviour::http_error(529, "Overloaded"));
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK(r.ok);
  CHECK(r.attempts == 3);
}

TEST_CASE("persistent 529 fails after the retries with the server's message") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::http_error(529, "Overloaded"));
  auto r = make(params_for(server, {{"retries", 1}})).complete(operator_request().dump());
  CHECK_FALSE(r.ok);
  CHECK(r.attempts == 2);
  CHECK_THAT(r.error, Catch::Contains("HTTP 529") && Catch::Contains("Overloaded"));
}

TEST_CASE("HTTP 404 (wrong model) is not retried and carries the server's message") {
  LlmTestServer server;
  server.push(LlmBehaviour::not_found("model: claude-nope"));
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK_FALSE(r.ok);
  CHECK(r.attempts == 1);
  CHECK(server.request_count() == 1);
  CHECK_THAT(r.error, Catch::Contains("404") && Catch::Contains("model: claude-nope"));
}

TEST_CASE("an answer slower than read_timeout_s is a timeout") {
  LlmTestServer server;
  server.push(LlmBehaviour::sleep(1500ms));
  const auto t0 = Clock::now();
  auto r = make(params_for(server, {{"read_timeout_s", 0.3}})).complete(operator_request().dump());
  CHECK_FALSE(r.ok);
  CHECK_THAT(r.error, Catch::Contains("timeout"));
  CHECK(r.attempts == 1);
  CHECK(seconds_since(t0) < 1.2);
}

TEST_CASE("the request's timeout_s bounds the wait") {
  LlmTestServer server;
  server.push(LlmBehaviour::sleep(1500ms));
  const auto t0 = Clock::now();
  auto r = make(params_for(server)).complete(operator_request(0.3).dump());
  CHECK_FALSE(r.ok);
  CHECK_THAT(r.error, Catch::Contains("timeout"));
  CHECK(seconds_since(t0) < 1.2);
}

TEST_CASE("a refused connection fails after the retries") {
  RefusedPort closed;
  auto r = make({{"base_url", closed.base_url()}, {"model", "m"}, {"retries", 2}, {"backoff_s", 0.01}})
               .complete(operator_request().dump());
  CHECK_FALSE(r.ok);
  CHECK(r.attempts == 3);
  CHECK_THAT(r.error, Catch::Contains("connect"));
}

TEST_CASE("an answer without a tool_use block is an error") {
  LlmTestServer server;
  server.push(LlmBehaviour::raw(
      200, R"({"type":"message","content":[{"type":"text","text":"I cannot."}]})"));
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK_FALSE(r.ok);
  CHECK(r.attempts == 1);
  CHECK_THAT(r.error, Catch::StartsWith("malformed_json: unexpected response"));
  CHECK(r.reason == arcmas::sdk::llm::kMalformedJson);
}

TEST_CASE("the body forces the tool and caches the system prompt") {
  LlmTestServer server;
  const auto req = operator_request(4.0);
  REQUIRE(make(params_for(server)).complete(req.dump()).ok);
  const auto got = server.last_request();
  const json body = got.json();
  CHECK(body["model"] == "claude-test");
  CHECK(body["max_tokens"] == 200);
  CHECK(body["temperature"] == 0.0);
  REQUIRE(body["system"].size() == 1);
  CHECK(body["system"][0]["type"] == "text");
  CHECK(body["system"][0]["text"] == "You operate a fan stage.");
  CHECK(body["system"][0]["cache_control"] == json{{"type", "ephemeral"}});
  REQUIRE(body["messages"].size() == 3);
  CHECK(body["messages"][0]["role"] == "user");
  CHECK(body["messages"][1] == json{{"role", "assistant"}, {"content", "Understood."}});
  CHECK(body["messages"][2]["content"] == req["messages"][3]["content"]);
  REQUIRE(body["tools"].size() == 1);
  CHECK(body["tools"][0]["name"] == "operator_output");
  CHECK(body["tools"][0]["description"] == "Return the operator decision.");
  CHECK(body["tools"][0]["input_schema"] == req["schema"]);
  CHECK(body["tool_choice"] == json{{"type", "tool"}, {"name", "operator_output"}});
  CHECK_FALSE(body.contains("timeout_s"));
  CHECK(got.header("x-api-key") == "ak-test-456");
  CHECK(got.header("anthropic-version") == "2023-06-01");
  CHECK(got.header("content-type") == "application/json");
}

TEST_CASE("params override max_tokens, temperature and the API version") {
  LlmTestServer server;
  auto backend = make(params_for(
      server, {{"max_tokens", 50}, {"temperature", 0.5}, {"anthropic_version", "2099-01-01"}}));
  REQUIRE(backend.complete(operator_request().dump()).ok);
  const auto got = server.last_request();
  CHECK(got.json()["max_tokens"] == 50);
  CHECK(got.json()["temperature"] == 0.5);
  CHECK(got.header("anthropic-version") == "2099-01-01");
}

TEST_CASE("an unset key variable is a ParamError naming it") {
  ::unsetenv("ARCMAS_TEST_ANTHROPIC_MISSING");
  sdk::Host host(nullptr);
  try {
    AnthropicBackend b(sdk::Params(json{{"model", "m"}, {"api_key_env", "ARCMAS_TEST_ANTHROPIC_MISSING"}}),
                       sdk::Context(json::object()), host);
    FAIL("no ParamError");
  } catch (const sdk::ParamError& e) {
    CHECK(e.key() == "api_key_env");
    CHECK_THAT(std::string(e.what()), Catch::Contains("ARCMAS_TEST_ANTHROPIC_MISSING"));
  }
}

TEST_CASE("six concurrent calls overlap on one instance") {
  LlmTestServer server;
  server.set_latency(300ms);
  auto backend = make(params_for(server));
  const std::string req = operator_request().dump();

  auto t0 = Clock::now();
  REQUIRE(backend.complete(req).ok);
  const double single = seconds_since(t0);

  std::vector<sdk::LlmBackend::Reply> replies(6);
  std::vector<std::thread> threads;
  t0 = Clock::now();
  for (int i = 0; i < 6; ++i)
    threads.emplace_back([&, i] { replies[static_cast<std::size_t>(i)] = backend.complete(req); });
  for (auto& t : threads) t.join();
  const double six = seconds_since(t0);

  std::cout << "anthropic concurrency: single " << single << " s, six in parallel " << six
            << " s, ratio " << six / single << "\n";
  for (const auto& r : replies) CHECK(r.ok);
  CHECK(six < 3.0 * single);
}

TEST_CASE("the plugin works through its C descriptor") {
  LlmTestServer server;
  ::setenv(kKeyVar, "ak-test-456", 1);
  const auto* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_LLM);
  CHECK(std::string(d->name) == "anthropic");
  json p = params_for(server);
  p["api_key_env"] = kKeyVar;
  const std::string params = p.dump();
  void* inst = d->create(nullptr, params.c_str(), R"({"name":"cloud","seed":1})");
  REQUIRE(inst);
  const auto* vt = static_cast<const arcmas_llm_vtable*>(d->vtable);
  arcmas_llm_reply reply{};
  const std::string req = operator_request().dump();
  CHECK(vt->complete(inst, req.c_str(), &reply) == ARCMAS_OK);
  CHECK(json::parse(reply.text) == json::parse(LlmBehaviour::kDefaultAnswer));
  d->destroy(inst);
}

TEST_CASE("the parameter schema is a strict draft-07 object with described keys") {
  const json s = json::parse(anthropic_param_schema);
  CHECK(s["$schema"] == "http://json-schema.org/draft-07/schema#");
  CHECK(s["additionalProperties"] == false);
  for (const auto& [k, v] : s["properties"].items()) CHECK(v.contains("description"));
}

TEST_CASE("an answer of 70 000 nested arrays (140 KB) is a malformed answer, not a stack overflow") {
  // The tool_use input is written back as compact JSON, which recurses once
  // per level: the bounded parse refuses the answer before that.
  const std::string deep = std::string(70'000, '[') + std::string(70'000, ']');
  LlmTestServer server;
  server.push(LlmBehaviour::raw(200, R"({"type":"message","content":[{"type":"tool_use","name":"operator_output",)"
                                     R"("input":)" + deep + "}]}"));
  auto r = make(params_for(server)).complete(operator_request().dump());
  CHECK_FALSE(r.ok);
  CHECK(r.attempts == 1);
  CHECK(r.reason == arcmas::sdk::llm::kMalformedJson);
  CHECK_THAT(r.error, Catch::StartsWith("malformed_json: the answer is nested deeper than 512 levels at byte"));
}
