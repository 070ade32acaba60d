#include <catch2/catch.hpp>

#include "arcmas/units.hpp"
#include "base/errors.hpp"
#include "plant/profile.hpp"

using namespace arcmas;
using nlohmann::json;

namespace {
SimTime s(double seconds) { return seconds_to_simtime(seconds); }
}  // namespace

TEST_CASE("durations accept s, min, h and d") {
  REQUIRE(parse_duration("2") == s(2));
  REQUIRE(parse_duration("2 s") == s(2));
  REQUIRE(parse_duration("5 min") == s(300));
  REQUIRE(parse_duration("20.5 h") == s(73800));
  REQUIRE(parse_duration("1 d") == s(86400));
  REQUIRE_FALSE(parse_duration("2 weeks").has_value());
  REQUIRE_FALSE(parse_duration("soon").has_value());
}

TEST_CASE("a staircase holds each level for one step and the last one after") {
  auto p = Profile::parse(json::parse(R"({"staircase": {"step": "4000 s", "levels": [0, -5, -10]}})"), "/T_out");
  CHECK(p->value(s(0)) == 0);
  CHECK(p->value(s(3999)) == 0);
  CHECK(p->value(s(4000)) == -5);
  CHECK(p->value(s(8000)) == -10);
  CHECK(p->value(s(99999)) == -10);
  CHECK(p->value(s(-10)) == 0);  // warm-up holds the t = 0 value
  CHECK(p->breakpoints(s(10000)) == std::vector<SimTime>{s(4000), s(8000)});
  CHECK(p->piecewise_constant());
}

TEST_CASE("knots interpolate linearly and hold their ends") {
  auto p = Profile::parse(json::parse(R"({"knots": [["1 h", -5], ["3 h", 5]]})"), "/T_out");
  CHECK(p->value(s(0)) == -5);
  CHECK(p->value(s(7200)) == Approx(0.0).margin(1e-12));
  CHECK(p->value(s(9000)) == Approx(2.5));
  CHECK(p->value(s(20000)) == 5);
  CHECK_FALSE(p->piecewise_constant());
  CHECK(p->breakpoints(s(20000)) == std::vector<SimTime>{s(3600), s(10800)});
}

TEST_CASE("steps, pulses, sums and daily repetition") {
  auto u0 = Profile::parse(json::parse(R"({"steps": [[0, 50], ["3 h", 40], ["8 h", 55]], "repeat": "1 d"})"), "/u0");
  CHECK(u0->value(s(2 * 3600)) == 50);
  CHECK(u0->value(s(3 * 3600)) == 40);
  CHECK(u0->value(s(23 * 3600)) == 55);
  CHECK(u0->value(s(24 * 3600 + 3600)) == 50);  // the next day starts again
  CHECK(u0->value(s(24 * 3600 + 4 * 3600)) == 40);
  auto b = u0->breakpoints(s(2 * 86400));
  CHECK(b == std::vector<SimTime>{s(3 * 3600), s(8 * 3600), s(86400), s(86400 + 3 * 3600), s(86400 + 8 * 3600)});

  auto burst = Profile::parse(json::parse(R"({"sum": [{"constant": 1}, {"pulse": {"start": "6 h", "duration": "2 h", "amplitude": 0.5}}]})"), "/q");
  CHECK(burst->value(s(6 * 3600 - 2)) == 1);
  CHECK(burst->value(s(6 * 3600)) == 1.5);
  CHECK(burst->value(s(8 * 3600)) == 1);
}

TEST_CASE("bad profiles name the offending key") {
  auto bad = [](const char* text) { return Profile::parse(json::parse(text), "/disturbances/T_out"); };
  REQUIRE_THROWS_WITH(bad(R"({"stairs": 1})"), Catch::Contains("unknown profile form 'stairs'"));
  REQUIRE_THROWS_WITH(bad(R"({"knots": [[10, 1], [5, 2]]})"), Catch::Contains("increase strictly"));
  try {
    bad(R"({"staircase": {"step": -1, "levels": [1]}})");
    FAIL("expected a KeyError");
  } catch (const KeyError& e) {
    CHECK(e.pointer() == "/disturbances/T_out/staircase/step");
  }
}
