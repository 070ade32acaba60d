// The llm supervisor's generated answer schema: one enum for the regime,
// a bounded integer per tunable, a bounded rationale, nothing else.
#include <catch2/catch.hpp>

#include "llm_supervisor.hpp"

using arcmas::plugins::LlmSupervisor;
using nlohmann::json;
using Tunable = arcmas::sdk::Context::Tunable;

TEST_CASE("llm_supervisor: the answer schema is generated from the tunables and regimes") {
  const std::vector<Tunable> tunables = {{"hold_s", "s", "how long a winner holds", 10, 600, 60},
                                         {"gain_x", "", "", 0.5, 499.5, 0}};
  const json s = LlmSupervisor::answer_schema(tunables, {"calm", "storm"}, "mode", 240);
  CHECK(s.at("type") == "object");
  CHECK(s.at("additionalProperties") == false);
  CHECK(s.at("required") == json{"mode", "hold_s", "gain_x", "rationale"});
  const auto& p = s.at("properties");
  CHECK(p.size() == 4);
  CHECK(p.at("mode").at("enum") == json{"calm", "storm"});
  CHECK(p.at("hold_s") == json{{"type", "integer"}, {"minimum", 10}, {"maximum", 600}, {"description", "how long a winner holds"}});
  // Fractional bounds become the whole numbers inside them; no description
  // falls back to the name.
  CHECK(p.at("gain_x").at("minimum") == 1);
  CHECK(p.at("gain_x").at("maximum") == 499);
  CHECK(p.at("gain_x").at("description") == "gain_x");
  CHECK(p.at("rationale") == json{{"type", "string"}, {"maxLength", 240}, {"description", "one short sentence"}});
}

TEST_CASE("llm_supervisor: the regime field's name is the caller's") {
  const json s = LlmSupervisor::answer_schema({}, {"only"}, "regime", 80);
  CHECK(s.at("required") == json{"regime", "rationale"});
  CHECK(s.at("properties").at("regime").at("enum") == json{"only"});
  CHECK(s.at("properties").at("rationale").at("maxLength") == 80);
}
