// LLM failure reasons across the C ABI: the sized reply (arcmas_llm_reply2)
// carries them as codes through call_llm2 and complete2, and plugins built
// against the first layout, which know only the error text, still load and
// still have their failures read right in both directions.
#include <catch2/catch.hpp>

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "arcmas/llm_reason.hpp"
#include "arcmas/plugin.hpp"
#include "config/document.hpp"
#include "llm/llm_router.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
namespace llm = arcmas::sdk::llm;
namespace sdk = arcmas::sdk;
using nlohmann::json;

namespace {

fs::path fixture(const std::string& name) { return arcmas::test::test_plugin_dir() / (name + ".so"); }

/** A router with the backend built against the first layout ("old") and
 *  the one built with the current SDK ("coded"), and one caller. */
struct Backends {
  arcmas::PluginLoader loader;
  arcmas::Document doc;
  arcmas::LlmRouter router;
  std::size_t caller;
  Backends()
      : doc(arcmas::load_yaml_text("llm_backends:\n  old: {plugin: " + fixture("old_llm_backend").string() +
                                       "}\n  coded: {plugin: " + fixture("coded_llm_backend").string() + "}\n",
                                   "backends.yaml")),
        router(doc, loader, 1),
        caller(router.add_caller(arcmas::LlmCallerKind::agent, "agent")) {}
  arcmas_llm_reply2 call(const std::string& backend, const json& request) {
    arcmas_llm_reply2 reply{};
    reply.struct_size = sizeof reply;
    router.call(caller, backend, request.dump(), &reply);
    return reply;
  }
};

/** The operator built against the first layout, asking @p backend of @p b
 *  with @p request (which must name the backend): the status and the error
 *  text it received, from its record. */
json old_caller_sees(Backends& b, const json& request) {
  const auto& plugin = b.loader.load(fixture("old_llm_caller").string(), ARCMAS_KIND_OPERATOR);
  const auto doc = arcmas::load_yaml_text("agent:\n  params: " + request.dump() + "\n", "agent.yaml");
  const std::size_t caller = b.router.add_caller(arcmas::LlmCallerKind::agent, "old_caller");
  arcmas::OperatorInstance op(
      plugin, doc, "/agent/params",
      json{{"name", "agent"}, {"signals", json::array()}, {"period_s", 60}, {"sample_period_s", 2}, {"mv", "u1"}, {"initial_u", 0}, {"seed", 1}, {"signal_info", json::object()}, {"mv_info", {{"u1", {{"unit", "%"}, {"format", ".1f"}, {"min", 0}, {"max", 100}}}}}},
      [&b, caller](const std::string& backend, std::string_view req, arcmas_llm_reply2* reply) {
        return b.router.call(caller, backend, req, reply);
      });
  const arcmas_observation obs{0, nullptr, 0};
  op.propose(obs);
  return json::parse(std::string(op.record()));
}

}  // namespace

TEST_CASE("the appended members sit past the first layouts, where the growth rule puts them", "[abi][growth]") {
  // The first layouts, as the frozen header of that time compiled them.
  CHECK(ARCMAS_HOST_FIRST_SIZE == 5 * sizeof(void*));
  CHECK(offsetof(arcmas_host, call_llm2) == ARCMAS_HOST_FIRST_SIZE);
  CHECK(sizeof(arcmas_host) == ARCMAS_HOST_FIRST_SIZE + sizeof(void*));
  CHECK(ARCMAS_LLM_VTABLE_MIN_SIZE == sizeof(void*));
  CHECK(offsetof(arcmas_llm_vtable, complete2) == sizeof(void*));
  // The sized reply begins with its size, then the status and the code.
  CHECK(offsetof(arcmas_llm_reply2, struct_size) == 0);
  CHECK(offsetof(arcmas_llm_reply2, status) == 4);
  CHECK(offsetof(arcmas_llm_reply2, reason) == 8);
  // The endpoint, the wait for its slot and the token counts were appended
  // after its first layout, which ends at the request's hash, in that
  // order; a reply of that size has none of them.
  CHECK(ARCMAS_LLM_REPLY2_FIRST_SIZE == offsetof(arcmas_llm_reply2, request_hash) + sizeof(void*));
  CHECK(offsetof(arcmas_llm_reply2, endpoint) == ARCMAS_LLM_REPLY2_FIRST_SIZE);
  CHECK(offsetof(arcmas_llm_reply2, queue_wait_s) == ARCMAS_LLM_REPLY2_FIRST_SIZE + sizeof(void*));
  CHECK(offsetof(arcmas_llm_reply2, prompt_tokens) == offsetof(arcmas_llm_reply2, queue_wait_s) + sizeof(double));
  CHECK_FALSE(ARCMAS_LLM_REPLY2_HAS(ARCMAS_LLM_REPLY2_FIRST_SIZE, endpoint));
  CHECK_FALSE(ARCMAS_LLM_REPLY2_HAS(ARCMAS_LLM_REPLY2_FIRST_SIZE, prompt_tokens));
  CHECK(ARCMAS_LLM_REPLY2_HAS(sizeof(arcmas_llm_reply2), prompt_tokens));
  CHECK(ARCMAS_LLM_REPLY2_HAS(sizeof(arcmas_llm_reply2), cached_tokens));
  // The codes are the counters' reasons, in their order, after "none".
  CHECK(ARCMAS_LLM_REASON_NONE == 0);
  for (std::size_t i = 0; i < llm::kReasons.size(); ++i) {
    CHECK(llm::code_of(static_cast<llm::Reason>(i)) == static_cast<int32_t>(i + 1));
    CHECK(llm::reason_of_code(static_cast<int32_t>(i + 1)) == static_cast<llm::Reason>(i));
  }
  CHECK_FALSE(llm::reason_of_code(ARCMAS_LLM_REASON_NONE).has_value());
  CHECK_FALSE(llm::reason_of_code(ARCMAS_LLM_REASON_TOO_LARGE + 1).has_value());  // a newer peer's
}

TEST_CASE("an LLM backend built against the first layout loads, and each failure is read from its text",
          "[abi][growth][loader]") {
  Backends b;
  const auto& plugin = b.loader.load(fixture("old_llm_backend").string(), ARCMAS_KIND_LLM);
  REQUIRE(plugin.descriptor->vtable_size == ARCMAS_LLM_VTABLE_MIN_SIZE);
  arcmas::LlmInstance direct(plugin, b.doc, "/llm_backends/old", json{{"name", "old"}, {"seed", 1}});
  CHECK_FALSE(direct.gives_reason_codes());

  const auto ok = b.call("old", {{"messages", json::array()}});
  CHECK(ok.status == ARCMAS_OK);
  CHECK(ok.reason == ARCMAS_LLM_REASON_NONE);
  CHECK(std::string(ok.text) == "{}");
  for (std::size_t i = 0; i < llm::kReasons.size(); ++i) {
    INFO("reason " << llm::kReasons[i]);
    const auto r = b.call("old", {{"messages", json::array()}, {"fail", i}});
    CHECK(r.status == ARCMAS_ERROR);
    CHECK(r.reason == llm::code_of(static_cast<llm::Reason>(i)));
    CHECK(std::string(r.error) == std::string(llm::kReasons[i]) + ": fixture failure");
    CHECK(r.attempts == 1);
  }
}

TEST_CASE("a backend built with the SDK gives each reason as a code, and the code wins over the text",
          "[abi][growth]") {
  Backends b;
  const auto& plugin = b.loader.load(fixture("coded_llm_backend").string(), ARCMAS_KIND_LLM);
  CHECK(plugin.descriptor->vtable_size == sizeof(arcmas_llm_vtable));
  arcmas::LlmInstance direct(plugin, b.doc, "/llm_backends/coded", json{{"name", "coded"}, {"seed", 1}});
  CHECK(direct.gives_reason_codes());

  // "fixture failure" names no reason: read as text, every one would be transport.
  REQUIRE(llm::classify_error("fixture failure") == llm::kTransport);
  for (std::size_t i = 0; i < llm::kReasons.size(); ++i) {
    INFO("reason " << llm::kReasons[i]);
    const auto r = b.call("coded", {{"messages", json::array()}, {"fail", i}});
    CHECK(r.status == ARCMAS_ERROR);
    CHECK(r.reason == llm::code_of(static_cast<llm::Reason>(i)));
    CHECK(std::string(r.error) == "fixture failure");
  }
  // A text whose prefix names another reason.
  const std::string misleading = "timeout: the server said 504, which reads like a timeout";
  REQUIRE(llm::classify_error(misleading) == llm::kTimeout);
  const auto r = b.call("coded", {{"messages", json::array()}, {"fail", llm::kHttpStatus}, {"text", misleading}});
  CHECK(r.reason == ARCMAS_LLM_REASON_HTTP_STATUS);
  CHECK(std::string(r.error) == misleading);
  CHECK(llm::reason_of(r) == llm::kHttpStatus);
}

TEST_CASE("a caller built against the first layout still reads each reason from the text it gets",
          "[abi][growth]") {
  Backends b;
  for (const std::string backend : {"old", "coded"})
    for (std::size_t i = 0; i < llm::kReasons.size(); ++i) {
      INFO(backend << ", reason " << llm::kReasons[i]);
      const auto seen = old_caller_sees(b, {{"backend", backend}, {"fail", i}});
      CHECK(seen["status"] == ARCMAS_ERROR);
      CHECK(llm::classify_error(seen["error"].get<std::string>()) == static_cast<llm::Reason>(i));
    }
  // The coded reason a text would belie reaches the old caller as the
  // reason's name in front of the text.
  const auto seen = old_caller_sees(
      b, {{"backend", "coded"}, {"fail", llm::kHttpStatus}, {"text", "timeout: reads like a timeout"}});
  CHECK(seen["error"] == "http_status: timeout: reads like a timeout");
  CHECK(llm::classify_error(seen["error"].get<std::string>()) == llm::kHttpStatus);
  // A text that already names its reason is passed on as it is.
  CHECK(old_caller_sees(b, {{"backend", "old"}, {"fail", llm::kSchema}})["error"] == "schema: fixture failure");
}

namespace {

struct FakeHost {
  int old_calls{0}, new_calls{0};
  arcmas_host table{};
  explicit FakeHost(uint32_t size) {
    table.struct_size = size;
    table.ctx = this;
    table.call_llm = [](void* ctx, const char*, const char*, arcmas_llm_reply* r) -> int32_t {
      ++static_cast<FakeHost*>(ctx)->old_calls;
      r->status = ARCMAS_ERROR;
      r->text = "";
      r->error = "timeout: from the first layout's call";
      return ARCMAS_ERROR;
    };
    table.call_llm2 = [](void* ctx, const char*, const char*, arcmas_llm_reply2* r) -> int32_t {
      ++static_cast<FakeHost*>(ctx)->new_calls;
      r->status = ARCMAS_ERROR;
      r->reason = ARCMAS_LLM_REASON_OUT_OF_RANGE;
      r->text = "";
      r->error = "timeout: a text that names another reason";
      return ARCMAS_ERROR;
    };
  }
};

}  // namespace

TEST_CASE("the SDK's Host calls call_llm2 only when the host's struct_size covers it", "[abi][growth]") {
  SECTION("a host of the current layout: the code") {
    FakeHost h(sizeof(arcmas_host));
    const auto r = arcmas::sdk::Host(&h.table).call_llm("b", "{}");
    CHECK(h.new_calls == 1);
    CHECK(h.old_calls == 0);
    CHECK(r.reason == ARCMAS_LLM_REASON_OUT_OF_RANGE);
    CHECK(llm::reason_of(r) == llm::kOutOfRange);
  }
  SECTION("a host of the first layout (call_llm2 lies past its size): the text") {
    FakeHost h(ARCMAS_HOST_FIRST_SIZE);
    const auto r = arcmas::sdk::Host(&h.table).call_llm("b", "{}");
    CHECK(h.new_calls == 0);
    CHECK(h.old_calls == 1);
    CHECK(r.reason == ARCMAS_LLM_REASON_TIMEOUT);
    CHECK(std::string(r.error) == "timeout: from the first layout's call");
  }
  SECTION("a host of the current layout that sets no call_llm2") {
    FakeHost h(sizeof(arcmas_host));
    h.table.call_llm2 = nullptr;
    const auto r = arcmas::sdk::Host(&h.table).call_llm("b", "{}");
    CHECK(h.old_calls == 1);
    CHECK(r.reason == ARCMAS_LLM_REASON_TIMEOUT);
  }
}

TEST_CASE("the cassette names a reason its error text would belie, and resuming serves it", "[abi][cassette]") {
  arcmas::test::TempDir dir("reason_cassette");
  const fs::path cassette = dir.path() / "calls.jsonl";
  {
    Backends b;
    b.router.record_to(cassette);
    arcmas::LlmRouter::Window w(b.router, 0);
    b.call("coded", {{"messages", json::array()}, {"fail", llm::kHttpStatus}, {"text", "timeout: not really"}});
    b.call("coded", {{"messages", json::array()}, {"fail", llm::kSchema}, {"text", "schema: as it says"}});
    b.call("old", {{"messages", json::array()}, {"fail", llm::kTooLarge}});
    w.close();
  }
  const std::string text = arcmas::test::read_file(cassette);
  std::vector<json> lines;
  for (std::size_t pos = 0, end; (end = text.find('\n', pos)) != std::string::npos; pos = end + 1)
    lines.push_back(json::parse(text.substr(pos, end - pos)));
  REQUIRE(lines.size() == 3);
  CHECK(lines[0].value("reason", "") == "http_status");
  CHECK_FALSE(lines[1].contains("reason"));            // the text already says it
  CHECK(lines[2].value("reason", "") == "too_large");  // as before the codes

  Backends again;
  again.router.serve_recorded(text);
  arcmas::LlmRouter::Window w(again.router, 0);
  const auto r = again.call("coded", {{"messages", json::array()}, {"fail", llm::kHttpStatus}, {"text", "timeout: not really"}});
  CHECK(r.reason == ARCMAS_LLM_REASON_HTTP_STATUS);
  CHECK(std::string(r.error) == "timeout: not really");
  w.close();
}

namespace {

/** A backend of a pool: it names the endpoint that answered and its wait. */
struct PooledBackend : sdk::LlmBackend {
  Reply complete(const std::string&) override {
    Reply r;
    r.ok = true;
    r.text = "{}";
    r.endpoint = "http://127.0.0.1:8081/v1";
    r.queue_wait_s = 0.25;
    return r;
  }
};

}  // namespace

TEST_CASE("the reply's appended endpoint and queue wait: written into a whole reply2, never past a first-layout one",
          "[abi][growth]") {
  CHECK(ARCMAS_LLM_REPLY2_FIRST_SIZE == offsetof(arcmas_llm_reply2, request_hash) + sizeof(const char*));
  sdk::detail::Instance<PooledBackend> inst(nullptr);
  inst.object = std::make_unique<PooledBackend>();
  using Table = sdk::detail::VTable<PooledBackend>;

  arcmas_llm_reply2 whole{};
  whole.struct_size = sizeof whole;
  REQUIRE(Table::complete2(&inst, "{}", &whole) == ARCMAS_OK);
  CHECK(std::string(whole.endpoint) == "http://127.0.0.1:8081/v1");
  CHECK(whole.queue_wait_s == 0.25);

  // A caller of the first layout: the bytes past it stay as they were.
  arcmas_llm_reply2 first{};
  first.struct_size = static_cast<uint32_t>(ARCMAS_LLM_REPLY2_FIRST_SIZE);
  first.endpoint = "untouched";
  first.queue_wait_s = -1;
  REQUIRE(Table::complete2(&inst, "{}", &first) == ARCMAS_OK);
  CHECK(std::string(first.text) == "{}");
  CHECK(std::string(first.endpoint) == "untouched");
  CHECK(first.queue_wait_s == -1);

  // Smaller than the first layout: not a reply2.
  arcmas_llm_reply2 small{};
  small.struct_size = static_cast<uint32_t>(ARCMAS_LLM_REPLY2_FIRST_SIZE - 1);
  CHECK(Table::complete2(&inst, "{}", &small) == ARCMAS_ERROR);
}
