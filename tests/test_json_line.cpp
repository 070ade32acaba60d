#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "output/json_line.hpp"

using arcmas::JsonLine;

TEST_CASE("a JSON line is valid JSON with the shortest exact numbers") {
  JsonLine l;
  l.number("t", 2.0).number("x", 0.1).number("big", 1e300).boolean("won", true).string("s", "a\"b\\c\n");
  l.begin_object("mv").number("u1", 50).null("u2").end_object().raw("detail", "{\"k\":1}");
  const std::string& text = l.str();
  CHECK(text == R"({"t":2,"x":0.1,"big":1e+300,"won":true,"s":"a\"b\\c\n","mv":{"u1":50,"u2":null},"detail":{"k":1}})");
  auto j = nlohmann::json::parse(text);
  CHECK(j.at("x").get<double>() == 0.1);
  CHECK(j.at("s") == "a\"b\\c\n");
}

TEST_CASE("non-finite numbers become null and bad UTF-8 becomes U+FFFD") {
  JsonLine l;
  l.number("nan", std::nan("")).number("inf", std::numeric_limits<double>::infinity());
  l.string("text", std::string("ok \xC3\xA9 bad \xFF\xC3 end"));
  auto j = nlohmann::json::parse(l.str());
  CHECK(j.at("nan").is_null());
  CHECK(j.at("inf").is_null());
  CHECK(j.at("text") == "ok \xC3\xA9 bad \xEF\xBF\xBD\xEF\xBF\xBD end");
}
