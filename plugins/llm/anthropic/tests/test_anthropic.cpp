// anthropic against the loopback test stand-in server (never the real API).
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "anthropic.hpp"
#include "anthropic_schema.hpp"
#include "campaign/request_broker.hpp"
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

// ---- endpoint pools, the budget of requests in flight, token counts ----

namespace {

/** Log lines a backend writes through its host (the summary at its end). */
struct LogCapture {
  std::vector<std::string> lines;
  arcmas_host table{};
  LogCapture() {
    table.struct_size = static_cast<uint32_t>(sizeof table);
    table.ctx = this;
    table.log = [](void* ctx, int32_t, const char* m) { static_cast<LogCapture*>(ctx)->lines.emplace_back(m); };
  }
};

/** ARCMAS_REQUEST_BROKER set while it lives, as a sweep sets it for its workers. */
struct BrokerVariable {
  explicit BrokerVariable(const std::string& socket) { ::setenv("ARCMAS_REQUEST_BROKER", socket.c_str(), 1); }
  ~BrokerVariable() { ::unsetenv("ARCMAS_REQUEST_BROKER"); }
};

/** @p n calls of @p backend at once, one thread each. */
std::vector<sdk::LlmBackend::Reply> at_once(AnthropicBackend& backend, int n, const std::string& req) {
  std::vector<sdk::LlmBackend::Reply> replies(static_cast<std::size_t>(n));
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i)
    threads.emplace_back([&, i] { replies[static_cast<std::size_t>(i)] = backend.complete(req); });
  for (auto& t : threads) t.join();
  return replies;
}

}  // namespace

TEST_CASE("a pool of two: idle endpoints take turns, and each reply names the one that answered") {
  LlmTestServer a, b;
  auto backend = make({{"base_url", {a.base_url(), b.base_url()}}, {"model", "m"}});
  std::map<std::string, int> by_endpoint;
  for (int i = 0; i < 10; ++i) {
    const auto r = backend.complete(operator_request().dump());
    REQUIRE(r.ok);
    ++by_endpoint[r.endpoint];
  }
  CHECK(a.request_count() == 5);
  CHECK(b.request_count() == 5);
  CHECK(by_endpoint == std::map<std::string, int>{{a.base_url(), 5}, {b.base_url(), 5}});
  CHECK(a.last_request().path == "/v1/messages");
  CHECK(backend.url_of(1) == b.base_url() + "/messages");
  // At once, with one slot each: the least loaded takes the next request.
  a.set_latency(150ms);
  b.set_latency(150ms);
  auto capped = make({{"endpoints", {{{"base_url", a.base_url()}, {"max_in_flight", 1}},
                                     {{"base_url", b.base_url()}, {"max_in_flight", 1}}}},
                      {"model", "m"}});
  for (const auto& r : at_once(capped, 6, operator_request().dump())) CHECK(r.ok);
  CHECK(a.request_count() + b.request_count() == 16);
  CHECK(a.request_count() >= 5 + 2);
  CHECK(b.request_count() >= 5 + 2);
  CHECK(a.max_concurrency() == 1);
  CHECK(b.max_concurrency() == 1);
}

TEST_CASE("a stopped endpoint's requests go to the other, which answers them all") {
  LlmTestServer a;
  std::optional<LlmTestServer> b;
  b.emplace();
  const std::string b_url = b->base_url();
  LogCapture log;
  ::setenv(kKeyVar, "ak-test-456", 1);
  sdk::Host host(&log.table);
  {
    AnthropicBackend backend(sdk::Params(json{{"base_url", {a.base_url(), b_url}},
                                              {"model", "m"},
                                              {"api_key_env", kKeyVar},
                                              {"retries", 2},
                                              {"backoff_s", 0.01},
                                              {"endpoint_down_s", 60}}),
                             sdk::Context(json{{"name", "cloud"}, {"seed", 9}}), host);
    for (int i = 0; i < 4; ++i) REQUIRE(backend.complete(operator_request(5).dump()).ok);
    CHECK(b->request_count() == 2);
    b.reset();  // its port now refuses connections
    int failed_over = 0;
    for (int i = 0; i < 6; ++i) {
      const auto r = backend.complete(operator_request(5).dump());
      INFO(r.error);
      CHECK(r.ok);
      CHECK(r.endpoint == a.base_url());
      // The refused one is asked without retries of its own, then passed over.
      if (r.attempts == 2) ++failed_over;
      else CHECK(r.attempts == 1);
    }
    CHECK(failed_over == 1);
    CHECK(a.request_count() == 2 + 6);
    const auto c = backend.pool().counts();
    CHECK(c.failovers == 1);
    CHECK(c.answered == std::vector<std::uint64_t>{8, 2});
  }
  // The backend's end logs what each endpoint answered.
  REQUIRE(log.lines.size() == 1);
  // Eleven slots taken: ten calls, one of them twice.
  CHECK_THAT(log.lines[0], Catch::StartsWith("anthropic: 11 requests, 0 waited for a slot; the budget this run's own"));
  CHECK_THAT(log.lines[0], Catch::Contains("answered: " + a.base_url() + " 8, " + b_url + " 2; 1 sent again"));
}

TEST_CASE("an endpoint answering 529 (overloaded) is passed over for the other, but not one answering 400") {
  LlmTestServer a, b;
  b.set_default(LlmBehaviour::http_error(529, "Overloaded"));
  auto backend = make({{"base_url", {b.base_url(), a.base_url()}}, {"model", "m"}, {"retries", 2},
                       {"backoff_s", 0.01}});
  const auto r = backend.complete(operator_request(5).dump());
  INFO(r.error);
  CHECK(r.ok);
  CHECK(r.endpoint == a.base_url());
  CHECK(r.attempts == 2);  // the overloaded one once, without its retries
  for (int i = 0; i < 3; ++i) CHECK(backend.complete(operator_request(5).dump()).endpoint == a.base_url());
  CHECK(b.request_count() == 1);
  // A request the server refuses as such (HTTP 400) would be refused by
  // any endpoint: it is not sent again.
  LlmTestServer c, d;
  c.push(LlmBehaviour::http_error(400, "bad request"));
  d.push(LlmBehaviour::http_error(400, "bad request"));
  auto other = make({{"base_url", {c.base_url(), d.base_url()}}, {"model", "m"}});
  const auto bad = other.complete(operator_request(5).dump());
  CHECK_FALSE(bad.ok);
  CHECK(bad.attempts == 1);
  CHECK(c.request_count() + d.request_count() == 1);
}

TEST_CASE("max_in_flight: 1 never lets two requests reach the server at once, and the wait is not the deadline's") {
  LlmTestServer server;
  server.set_latency(150ms);
  auto backend = make(params_for(server, {{"max_in_flight", 1}}));
  // Deadlines of 0.5 s each: a call that counted its wait for the slot (up
  // to 0.75 s here) against it would be late.
  const auto replies = at_once(backend, 6, operator_request(0.5).dump());
  CHECK(server.max_concurrency() == 1);
  CHECK(server.request_count() == 6);
  int waited = 0;
  for (const auto& r : replies) {
    INFO(r.error);
    CHECK(r.ok);
    CHECK(r.endpoint == server.base_url());
    CHECK(r.latency_s < 0.45);  // the exchange alone
    if (r.queue_wait_s > 0.1) ++waited;
  }
  CHECK(waited >= 3);
  const auto c = backend.pool().counts();
  CHECK(c.requests == 6);
  CHECK(c.queued >= 3);
  CHECK_FALSE(backend.pool().shared());
}

TEST_CASE("under a campaign's broker, two backends (two runs) share one budget of one") {
  LlmTestServer server;
  server.set_latency(100ms);
  arcmas::RequestBroker broker;
  BrokerVariable variable(broker.socket_path().string());
  auto run_1 = make(params_for(server, {{"max_in_flight", 1}}));
  auto run_2 = make(params_for(server, {{"max_in_flight", 1}}));
  REQUIRE(run_1.pool().shared());
  std::vector<sdk::LlmBackend::Reply> first, second;
  std::thread t([&] { first = at_once(run_1, 3, operator_request().dump()); });
  second = at_once(run_2, 3, operator_request().dump());
  t.join();
  for (const auto* replies : {&first, &second})
    for (const auto& r : *replies) {
      INFO(r.error);
      CHECK(r.ok);
    }
  CHECK(server.request_count() == 6);
  CHECK(server.max_concurrency() == 1);
  const auto stats = broker.stats();
  REQUIRE(stats.endpoints.size() == 1);
  CHECK(stats.endpoints[0].url == server.base_url());
  CHECK(stats.endpoints[0].granted == 6);
  CHECK(stats.endpoints[0].peak == 1);
  // Each backend alone, with its own budget of one, would have let two in.
  CHECK(run_1.pool().counts().requests + run_2.pool().counts().requests == 6);
}

TEST_CASE("a wait for a slot longer than max_queue_wait_s is a timeout that sends nothing") {
  LlmTestServer server;
  server.set_latency(600ms);
  auto backend = make(params_for(server, {{"max_in_flight", 1}, {"max_queue_wait_s", 0.1}}));
  const std::string req = operator_request().dump();
  sdk::LlmBackend::Reply first, second;
  std::thread t([&] { first = backend.complete(req); });
  std::this_thread::sleep_for(100ms);
  second = backend.complete(req);
  t.join();
  CHECK(first.ok);
  CHECK_FALSE(second.ok);
  CHECK(second.reason == sdk::llm::kTimeout);
  CHECK(second.attempts == 0);
  CHECK_THAT(second.error, Catch::StartsWith("timeout: no slot of 1 endpoint came free within max_queue_wait_s"));
  CHECK(server.request_count() == 1);
  CHECK(backend.pool().counts().gave_up == 1);
}

TEST_CASE("bad pools are ParamErrors on their key") {
  auto key_of = [](json p) {
    p["model"] = "m";
    try {
      make(p);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return std::string("<none>");
  };
  const std::string u = "http://127.0.0.1:9/v1";
  CHECK(key_of({{"base_url", json::array()}}) == "base_url");
  CHECK(key_of({{"base_url", {u, "ftp://x"}}}) == "base_url.1");
  CHECK(key_of({{"base_url", {u, u + "/"}}}) == "base_url.1");  // the same endpoint twice
  CHECK(key_of({{"base_url", "not a url"}}) == "base_url");
  CHECK(key_of({{"base_url", u}, {"endpoints", {{{"base_url", u}}}}}) == "endpoints");
  CHECK(key_of({{"endpoints", {{{"base_url", u}, {"max_in_flight", 0}}}}}) == "endpoints.0.max_in_flight");
  CHECK(key_of({{"endpoints", {{{"url", u}}}}}) == "endpoints.0.url");
  CHECK(key_of({{"max_in_flight", 5000}}) == "max_in_flight");
  CHECK(key_of({{"max_queue_wait_s", 4000}}) == "max_queue_wait_s");
  CHECK(key_of({{"endpoint_down_s", -1}}) == "endpoint_down_s");
  CHECK(key_of({{"endpoints", {{{"base_url", u}, {"max_in_flight", 2}}}}}) == "<none>");
  // The default endpoint, when none is named, is the public API's.
  CHECK(key_of(json::object()) == "<none>");
  CHECK(make({{"model", "m"}}).url() == "https://api.anthropic.com/v1/messages");
}

TEST_CASE("the prompt's token counts are read from the Messages API's usage") {
  LlmTestServer server;
  auto backend = make(params_for(server));
  const std::string req = operator_request().dump();
  // The whole body as written: a merge patch would drop the null members.
  auto counts = [&](json usage) {
    const json body = {{"type", "message"},
                       {"content", {{{"type", "tool_use"}, {"name", "operator_output"}, {"input", {{"mode", "IDLE"}}}}}},
                       {"usage", std::move(usage)}};
    server.push(LlmBehaviour::raw(200, body.dump()));
    const auto r = backend.complete(req);
    REQUIRE(r.ok);
    return std::pair{r.prompt_tokens, r.cached_tokens};
  };
  using Counts = std::pair<std::optional<std::int64_t>, std::optional<std::int64_t>>;
  SECTION("a cache hit: evaluated, read and written are three parts of the prompt") {
    CHECK(counts({{"input_tokens", 50}, {"cache_read_input_tokens", 1800}, {"cache_creation_input_tokens", 0},
                  {"output_tokens", 30}}) == Counts{1850, 1800});
    CHECK(counts({{"input_tokens", 50}, {"cache_read_input_tokens", 0}, {"cache_creation_input_tokens", 1800}}) ==
          Counts{1850, 0});
  }
  SECTION("no cache counts (the stand-in's usage), or null ones: the prompt's count alone") {
    const auto r = backend.complete(req);  // usage: input_tokens 10, output_tokens 10
    REQUIRE(r.ok);
    CHECK(r.prompt_tokens == std::optional<std::int64_t>(10));
    CHECK_FALSE(r.cached_tokens);
    CHECK(counts({{"input_tokens", 7}, {"cache_read_input_tokens", nullptr}, {"cache_creation_input_tokens", nullptr}}) ==
          Counts{7, std::nullopt});
  }
  SECTION("counts that are not whole non-negative numbers give none") {
    CHECK(counts({{"input_tokens", 7}, {"cache_read_input_tokens", "12"}}) == Counts{});
    CHECK(counts({{"input_tokens", -1}}) == Counts{});
    CHECK(counts({{"input_tokens", 1}, {"cache_read_input_tokens", std::numeric_limits<std::int64_t>::max()}}) ==
          Counts{});
    CHECK(counts({{"input_tokens", std::numeric_limits<std::uint64_t>::max()}}) == Counts{});
    CHECK(counts({{"input_tokens", 2.5}, {"cache_read_input_tokens", 3}}) == Counts{});
    CHECK(counts({{"cache_read_input_tokens", 3}}) == Counts{});
    // OpenAI's names are not this wire format's.
    CHECK(counts({{"prompt_tokens", 9}, {"prompt_tokens_details", {{"cached_tokens", 4}}}}) == Counts{});
  }
}

TEST_CASE("the endpoint, the wait and the token counts cross the C descriptor where the reply has room") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::valid().with_body(
      {{"usage", {{"input_tokens", 20}, {"cache_read_input_tokens", 280}, {"cache_creation_input_tokens", 0}}}}));
  ::setenv(kKeyVar, "ak-test-456", 1);
  const auto* d = arcmas_plugin_entry();
  json p = params_for(server, {{"max_in_flight", 2}});
  p["api_key_env"] = kKeyVar;
  const std::string params = p.dump();
  void* inst = d->create(nullptr, params.c_str(), R"({"name":"cloud","seed":1})");
  REQUIRE(inst);
  const auto* vt = static_cast<const arcmas_llm_vtable*>(d->vtable);
  const std::string req = operator_request().dump();
  arcmas_llm_reply2 reply{};
  reply.struct_size = sizeof reply;
  reply.queue_wait_s = -1;
  CHECK(vt->complete2(inst, req.c_str(), &reply) == ARCMAS_OK);
  REQUIRE(reply.endpoint);
  CHECK(std::string(reply.endpoint) == server.base_url());
  CHECK(reply.queue_wait_s >= 0);
  CHECK(reply.queue_wait_s < 0.1);
  CHECK(reply.prompt_tokens == 300);
  CHECK(reply.cached_tokens == 280);
  // A caller of the first layout gets its answer and nothing past it.
  arcmas_llm_reply2 older{};
  older.struct_size = static_cast<uint32_t>(ARCMAS_LLM_REPLY2_FIRST_SIZE);
  older.prompt_tokens = 7;
  CHECK(vt->complete2(inst, req.c_str(), &older) == ARCMAS_OK);
  CHECK(json::parse(older.text) == json::parse(LlmBehaviour::kDefaultAnswer));
  CHECK(older.endpoint == nullptr);
  CHECK(older.prompt_tokens == 7);
  d->destroy(inst);
}
