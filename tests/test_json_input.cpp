// JSON files read back (config/json_input): every way a text is refused is
// a ConfigError naming the file and, where the parser knows it, the line
// and column.
#include <catch2/catch.hpp>

#include <string>

#include "base/errors.hpp"
#include "config/json_input.hpp"

using arcmas::ConfigError;
using arcmas::json_line_col;
using arcmas::parse_json_input;

TEST_CASE("a JSON file within the bounds is read as written", "[json_input]") {
  CHECK(parse_json_input("{\"a\": [1, 2]}\n", "m.json") == nlohmann::json{{"a", {1, 2}}});
}

TEST_CASE("malformed JSON is located at the byte the parser stopped at", "[json_input]") {
  CHECK(json_line_col("ab\ncd", 0) == "1:1");
  CHECK(json_line_col("ab\ncd", 4) == "2:2");
  REQUIRE_THROWS_AS(parse_json_input("{\n  \"a\": ,\n}", "m.json"), ConfigError);
  REQUIRE_THROWS_WITH(parse_json_input("{\n  \"a\": ,\n}", "m.json"), Catch::StartsWith("m.json:2:8: not JSON: "));
}

TEST_CASE("JSON nested past the bound is located at the bracket that passes it", "[json_input]") {
  const std::string text = "{\n  \"junk\": " + std::string(600, '[') + std::string(600, ']') + "\n}\n";
  // Level 1 is the object; level 513 is the 512th bracket, from column 11.
  REQUIRE_THROWS_WITH(parse_json_input(text, "m.json"),
                      "m.json:2:" + std::to_string(11 + 511) + ": not JSON: nested deeper than 512 levels at byte " +
                          std::to_string(12 + 511) + "; expected a flatter JSON text");
}

TEST_CASE("a number too large for a double is refused naming the file", "[json_input]") {
  REQUIRE_THROWS_WITH(parse_json_input("{\"a\": 1e999}", "m.json"), Catch::StartsWith("m.json: not JSON: "));
}
