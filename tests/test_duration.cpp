// The one duration parser (arcmas/duration.hpp) and the three readers
// that use it: plugin parameters, the run document and profiles.
#include <catch2/catch.hpp>

#include "arcmas/duration.hpp"
#include "arcmas/params.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/run_config.hpp"
#include "plant/profile.hpp"

using arcmas::SimTime;
using Catch::Contains;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {
constexpr SimTime kSecond = 1'000'000;
}  // namespace

TEST_CASE("duration_value reads numbers as seconds and strings with a unit", "[duration]") {
  CHECK(sdk::duration_value(json(90)) == 90 * kSecond);
  CHECK(sdk::duration_value(json(1.5)) == 1'500'000);
  CHECK(sdk::duration_value(json("90")) == 90 * kSecond);
  CHECK(sdk::duration_value(json("90 s")) == 90 * kSecond);
  CHECK(sdk::duration_value(json("90 sec")) == 90 * kSecond);
  CHECK(sdk::duration_value(json("250 ms")) == 250'000);
  CHECK(sdk::duration_value(json("2 min")) == 120 * kSecond);
  CHECK(sdk::duration_value(json("1.5 h")) == 5400 * kSecond);
  CHECK(sdk::duration_value(json("1 d")) == 86400 * kSecond);
  CHECK(sdk::duration_value(json("  2min  ")) == 120 * kSecond);
  CHECK(sdk::duration_value(json("1e3 ms")) == kSecond);
  // Rounded to the microsecond; the sign is left to the caller.
  CHECK(sdk::duration_value(json(0.0000014)) == 1);
  CHECK(sdk::duration_value(json("-5 s")) == -5 * kSecond);
}

TEST_CASE("duration_value refuses what is not a duration", "[duration]") {
  for (const json& bad : {json("2 weeks"), json("soon"), json(""), json("5 s s"), json("1e999 h"),
                          json(true), json(nullptr), json::array({1}), json::object()}) {
    INFO(bad.dump());
    CHECK_FALSE(sdk::duration_value(bad).has_value());
  }
}

TEST_CASE("not_a_duration names the value and examples of the accepted forms", "[duration]") {
  CHECK(sdk::not_a_duration(json("5 weeks")) ==
        "expected a duration such as 60, \"2 min\" or \"1.5 h\", got \"5 weeks\"");
  CHECK(sdk::not_a_duration(json(true), "1 d") == "expected a duration such as 1 d, got true");
}

TEST_CASE("Params::duration uses the parser and its message", "[duration][params]") {
  const sdk::Params p(json{{"a", "2 min"}, {"b", 30}, {"bad", "5 weeks"}}, "loop");
  CHECK(p.duration("a") == 120 * kSecond);
  CHECK(p.duration("b") == 30 * kSecond);
  CHECK(p.duration("missing", 7) == 7);
  CHECK(p.duration_s("a", 0) == 120.0);
  try {
    (void)p.duration("bad");
    FAIL("no ParamError");
  } catch (const sdk::ParamError& e) {
    CHECK(e.key() == "loop.bad");
    CHECK(std::string(e.what()) == "expected a duration such as 60, \"2 min\" or \"1.5 h\", got \"5 weeks\"");
  }
}

TEST_CASE("profiles use the parser, with examples on their own scale", "[duration][profile]") {
  auto p = arcmas::Profile::parse(json::parse(R"({"pulse": {"start": "1 h", "duration": 600, "amplitude": 2}})"),
                                  "/d");
  CHECK(p->value(3600 * kSecond) == 2);
  CHECK(p->value(4200 * kSecond) == 0);
  try {
    arcmas::Profile::parse(json::parse(R"({"constant": 1, "repeat": "5 weeks"})"), "/d");
    FAIL("no KeyError");
  } catch (const arcmas::KeyError& e) {
    CHECK(e.pointer() == "/d/repeat");
    CHECK(std::string(e.what()) == "expected a duration such as 3600, \"2 min\" or \"6 h\", got \"5 weeks\"");
  }
}

TEST_CASE("the run document uses the parser, located in the YAML", "[duration][run_config]") {
  {
    arcmas::Document doc = arcmas::load_yaml_text("duration: 5 weeks\n", "r.yaml");
    REQUIRE_THROWS_WITH(arcmas::read_run_config(doc),
                        "r.yaml:1:1: duration: expected a duration such as 60, \"2 min\" or \"1.5 h\", got \"5 weeks\"");
  }
  {
    arcmas::Document doc = arcmas::load_yaml_text("duration: [1]\n", "r.yaml");
    REQUIRE_THROWS_WITH(arcmas::read_run_config(doc), "r.yaml:1:1: duration: expected a duration, got [1]");
  }
  {
    arcmas::Document doc = arcmas::load_yaml_text("duration: 0 s\n", "r.yaml");
    REQUIRE_THROWS_WITH(arcmas::read_run_config(doc), "r.yaml:1:1: duration: must be > 0, got \"0 s\"");
  }
}
