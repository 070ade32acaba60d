// The replay plugin is a declaration: its schema hands the cassette to the
// host (x-arcmas-cassette), which answers the backend's calls itself; the
// answering is tested with the router (tests/test_llm_router.cpp).
#include <catch2/catch.hpp>

#include <string>

#include "replay.hpp"
#include "replay_schema.hpp"

using nlohmann::json;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

TEST_CASE("the parameter schema is a strict draft-07 object that hands its cassette to the host") {
  const json s = json::parse(replay_param_schema);
  CHECK(s["$schema"] == "http://json-schema.org/draft-07/schema#");
  CHECK(s["additionalProperties"] == false);
  for (const auto& [k, v] : s["properties"].items()) CHECK(v.contains("description"));
  CHECK(s["properties"]["cassette"]["x-arcmas-cassette"] == true);
  CHECK(s["required"] == json::array({"cassette"}));
}

TEST_CASE("asked directly through the C descriptor, the plugin says the host answers, as a fatal error") {
  const auto* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_LLM);
  const std::string params = json{{"cassette", "calls.jsonl"}}.dump();
  void* inst = d->create(nullptr, params.c_str(), "{}");
  REQUIRE(inst);
  const auto* vt = static_cast<const arcmas_llm_vtable*>(d->vtable);
  arcmas_llm_reply reply{};
  CHECK(vt->complete(inst, R"({"messages":[]})", &reply) == ARCMAS_FATAL);
  CHECK_THAT(std::string(reply.error), Catch::Contains("the host answers this backend from its cassette calls.jsonl"));
  d->destroy(inst);
}
