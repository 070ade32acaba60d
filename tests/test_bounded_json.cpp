// The SDK's bounded JSON parse: limits on depth, size and value count,
// checked while parsing, with the byte where a text went too deep.
#include <catch2/catch.hpp>

#include <string>

#include "arcmas/toolkit/bounded_json.hpp"

using arcmas::sdk::JsonLimitError;
using arcmas::sdk::JsonLimits;
using arcmas::sdk::parse_bounded_json;
using arcmas::sdk::parse_bounded_json_or_discarded;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {
std::string nested(std::size_t n, const std::string& inner = "") {
  return std::string(n, '[') + inner + std::string(n, ']');
}
}  // namespace

TEST_CASE("a text within the limits parses as nlohmann's parser reads it", "[bounded_json]") {
  const std::string text = R"({"a": [1, 2.5, {"b": null}], "c": "x[{"})";
  CHECK(parse_bounded_json(text) == json::parse(text));
  CHECK(parse_bounded_json(nested(512)) == json::parse(nested(512)));
}

TEST_CASE("a text one level past the depth bound is refused, at the bracket that opens that level",
          "[bounded_json]") {
  // The brackets inside the string do not count.
  const std::string text = R"({"s": "[[[[", "a": )" + nested(512) + "}";
  const JsonLimits limits{513};
  CHECK(parse_bounded_json(text, limits).is_object());
  try {
    (void)parse_bounded_json(text);
    FAIL("no error");
  } catch (const JsonLimitError& e) {
    CHECK_THAT(e.what(), Contains("nested deeper than 512 levels at byte"));
    // The object is level 1; the array at byte 19 is level 2, so level 513
    // opens 511 brackets further on.
    CHECK(e.byte() == 19 + 511);
  }
}

TEST_CASE("a deep text is refused without building it (70 000 levels, as a hostile answer)", "[bounded_json]") {
  const std::string text = R"({"content": [{"type": "text", "text": "x", "extra": )" + nested(70'000) + "}]}";
  CHECK_THROWS_AS(parse_bounded_json(text), JsonLimitError);
  std::string why;
  const json j = parse_bounded_json_or_discarded(text, &why);
  CHECK(j.is_discarded());
  CHECK_THAT(why, Contains("nested deeper than 512 levels"));
  // Unclosed, too: the bound is met before the end of the text is seen.
  CHECK_THROWS_WITH(parse_bounded_json(std::string(100'000, '[')), Contains("nested deeper"));
}

TEST_CASE("size and value count are bounded", "[bounded_json]") {
  JsonLimits limits;
  limits.max_bytes = 10;
  CHECK_THROWS_WITH(parse_bounded_json("[1, 2, 3, 4, 5]", limits), Contains("more than 10 bytes (15)"));
  limits = JsonLimits{};
  limits.max_values = 5;
  CHECK(parse_bounded_json("[1, 2, 3, 4]", limits).size() == 4);  // the array is a value too
  CHECK_THROWS_WITH(parse_bounded_json("[1, 2, 3, 4, 5]", limits), Contains("more than 5 values"));
}

TEST_CASE("malformed JSON is the parser's own error, or a discarded value", "[bounded_json]") {
  CHECK_THROWS_AS(parse_bounded_json("{\"a\": }"), json::parse_error);
  std::string why;
  CHECK(parse_bounded_json_or_discarded("{\"a\": }", &why).is_discarded());
  CHECK_THAT(why, Contains("parse error"));
  CHECK_FALSE(parse_bounded_json_or_discarded("{\"a\": 1}").is_discarded());
}
