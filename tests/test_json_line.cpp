#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <fmt/format.h>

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

namespace {

/** A string as JsonLine writes it, one byte at a time: the rule its runs
 *  of plain ASCII must keep. */
std::string quoted_byte_by_byte(const std::string& s) {
  std::string out = "\"";
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      std::size_t n = (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
      if (n != 0 && i + n <= s.size())
        for (std::size_t k = 1; k < n; ++k)
          if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) n = 0;
      if (n == 0 || i + n > s.size()) {
        out += "\xEF\xBF\xBD";
      } else {
        out.append(s, i, n);
        i += n - 1;
      }
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20) {
      out += fmt::format("\\u{:04x}", c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

}  // namespace

TEST_CASE("a JSON line's strings: runs of plain ASCII and the bytes between them, whatever their mix") {
  std::mt19937 rng(3);
  const std::string pieces[] = {"plain text of some length, past sixteen bytes", "\"", "\\", "\n", "\x01", "\x1f",
                                "\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x90\x84", "\xff", "\xc3", "\xe2\x82", "x"};
  for (int k = 0; k < 3000; ++k) {
    std::string s;
    const int n = static_cast<int>(rng() % 12);
    for (int i = 0; i < n; ++i) s += pieces[rng() % (sizeof pieces / sizeof pieces[0])];
    JsonLine l;
    l.string("s", s);
    INFO(nlohmann::json(s).dump(-1, ' ', true, nlohmann::json::error_handler_t::replace));
    REQUIRE(l.str() == "{\"s\":" + quoted_byte_by_byte(s) + "}");
  }
}
