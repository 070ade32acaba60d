// summarize_backends: which model answers which role, stand-ins marked.
#include <catch2/catch.hpp>

#include "report/backend_summary.hpp"

using arcmas::summarize_backends;
using nlohmann::json;

TEST_CASE("backend summary: no LLM, operators and a supervisor, a controller with a named model") {
  CHECK(summarize_backends(json{{"config", json::object()}, {"plugins", json::array()}}).text == "none (no LLM)");

  const json mas = {
      {"config", {{"llm_backends", {{"operator", {{"plugin", "emulated"}}}, {"supervisor", {{"plugin", "replay"}}}}}}},
      {"plugins",
       {{{"role", "plant"}},
        {{"role", "agent:a"}, {"backends", {"operator"}}},
        {{"role", "agent:b"}, {"backends", {"operator"}}},
        {{"role", "orchestrator"}},
        {{"role", "supervisor"}, {"backends", {"supervisor"}}},
        {{"role", "llm:operator"}, {"plugin", "emulated"}, {"stand_in", true}},
        {{"role", "llm:supervisor"}, {"plugin", "replay"}}}}};
  const auto s = summarize_backends(mas);
  CHECK(s.text == "operators: emulated (stand-in); supervisor: replay");
  CHECK(s.stand_in_roles == std::vector<std::string>{"operators"});
  CHECK(s.stand_in_plugins == std::vector<std::string>{"emulated"});

  const json mono = {
      {"config", {{"llm_backends", {{"big", {{"plugin", "openai_compat"}, {"model", "qwen2.5-7b-instruct"}}}}}}},
      {"plugins", {{{"role", "controller"}, {"backends", {"big"}}}, {{"role", "llm:big"}}}}};
  const auto m = summarize_backends(mono);
  CHECK(m.text == "controller: openai_compat qwen2.5-7b-instruct");
  CHECK(m.stand_in_roles.empty());
}

TEST_CASE("backend summary: agents on two backends list both, once each") {
  const json two = {
      {"config", {{"llm_backends", {{"x", {{"plugin", "emulated"}}}, {"y", {{"plugin", "anthropic"}, {"model", "m"}}}}}}},
      {"plugins",
       {{{"role", "agent:a"}, {"backends", {"x"}}},
        {{"role", "agent:b"}, {"backends", {"y"}}},
        {{"role", "agent:c"}, {"backends", {"x"}}},
        {{"role", "llm:x"}, {"stand_in", true}},
        {{"role", "llm:y"}}}}};
  CHECK(summarize_backends(two).text == "operators: emulated (stand-in), anthropic m");
}

TEST_CASE("backend summary: the stand-in mark is the plugin's, whatever its name") {
  // A backend is a stand-in because its plugin entry says so, not because
  // of what its plugin is called.
  const json m = {
      {"config", {{"llm_backends", {{"x", {{"plugin", "scripted"}}}, {"y", {{"plugin", "emulated"}}}}}}},
      {"plugins",
       {{{"role", "agent:a"}, {"backends", {"x"}}},
        {{"role", "supervisor"}, {"backends", {"y"}}},
        {{"role", "llm:x"}, {"plugin", "scripted"}, {"stand_in", true}},
        {{"role", "llm:y"}, {"plugin", "emulated"}}}}};
  const auto s = summarize_backends(m);
  CHECK(s.text == "operators: scripted (stand-in); supervisor: emulated");
  CHECK(s.stand_in_roles == std::vector<std::string>{"operators"});
  CHECK(s.stand_in_plugins == std::vector<std::string>{"scripted"});
}
