// The canonical-text check against nlohmann's own parse and dump: a text it
// accepts must be one that dump() gives back byte for byte, and the texts
// dump() writes (the requests the project's agents send) must pass it.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "arcmas/toolkit/canonical_json.hpp"

using nlohmann::json;
using arcmas::sdk::is_canonical_json;
using arcmas::sdk::JsonMember;

namespace {

/** What the check must agree with: the text parses within the bounds and
 *  dumps back to itself. */
bool dumps_back(const std::string& text) {
  try {
    return arcmas::sdk::parse_bounded_json(text).dump() == text;
  } catch (const std::exception&) {
    return false;
  }
}

/** SplitMix64, for the random documents below. */
struct Draw {
  std::uint64_t x;
  std::uint64_t next() {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
};

json random_value(Draw& d, int depth) {
  static const std::vector<std::string> pieces{"a", "Z", "timeout_s", "\u00e9", "\u20ac", "\U0001F600", "/", " ",
                                               std::string(1, '\x7f'), "\"", "\\", "\n", "\t", std::string(1, '\x01')};
  // Keys without escapes (the check refuses an escaped key, which the
  // project's requests never have), strings with any.
  auto text = [&](std::size_t n_pieces) {
    std::string s;
    for (std::size_t i = d.below(6); i > 0; --i) s += pieces[d.below(n_pieces)];
    return s;
  };
  switch (depth > 3 ? d.below(5) : d.below(7)) {
    case 0: return nullptr;
    case 1: return d.below(2) == 0;
    case 2: return static_cast<std::int64_t>(d.next()) >> (4 + d.below(60));  // at most 18 digits
    case 3: {
      const double v = static_cast<double>(static_cast<std::int64_t>(d.next() >> 11)) * 1e-9 *
                       (d.below(2) ? 1.0 : -1.0) * (d.below(3) == 0 ? 1e200 : 1.0);
      return v;
    }
    case 4: return text(pieces.size());
    case 5: {
      json a = json::array();
      for (std::size_t i = d.below(4); i > 0; --i) a.push_back(random_value(d, depth + 1));
      return a;
    }
    default: {
      json o = json::object();
      for (std::size_t i = d.below(5); i > 0; --i) o[text(9)] = random_value(d, depth + 1);
      return o;
    }
  }
}

}  // namespace

TEST_CASE("canonical JSON: what dump() writes passes, and a text that passes dumps back to itself") {
  Draw d{7};
  std::size_t accepted = 0;
  for (int k = 0; k < 3000; ++k) {
    const std::string text = random_value(d, 0).dump(-1, ' ', false, json::error_handler_t::replace);
    INFO(text);
    if (is_canonical_json(text)) ++accepted;
    CHECK(is_canonical_json(text) == dumps_back(text));
    // Every prefix and one-byte change of it: never accepted unless it dumps back.
    const std::string cut = text.substr(0, d.below(text.size() + 1));
    if (is_canonical_json(cut)) CHECK(dumps_back(cut));
    std::string changed = text;
    if (!changed.empty()) changed[d.below(changed.size())] = "{}[]\",:\\ 0-.eE\x80\xC3\xED\xFFu"[d.below(21)];
    if (is_canonical_json(changed)) CHECK(dumps_back(changed));
  }
  CHECK(accepted > 2500);
}

TEST_CASE("canonical JSON: texts that parse but dump differently are refused") {
  for (const char* text : {" {}", "{} ", "{\"b\":1,\"a\":2}", "{\"a\":1,\"a\":2}", "{\"ab\":1,\"a\":2}",
                           "{\"\xc3\xa9\":1,\"z\":2}", "{\"a\": 1}", "[1, 2]", "1.50",
                           "1E5", "1e5", "-0", "01", "1.0e0", "\"\\/\"", "\"\\u0041\"", "\"\\u000A\"", "\"\\u001F\"",
                           "\"\\u00e9\"", "{\"a\\n\":1}", "123456789012345678901", "1e400", "\"\xC0\xAF\"",
                           "\"\xED\xA0\x80\"", "\"\xF4\x90\x80\x80\"", "\"\xE2\x82\"", "tru", "nul", "[1,]", "{\"a\":}",
                           ""}) {
    INFO(text);
    CHECK_FALSE(is_canonical_json(text));
  }
  for (const char* text : {"{}", "[]", "0", "-1", "1.5", "1e+100", "-0.0", "\"\\u001f\"", "\"\\n\\t\\\\\\\"\"",
                           "\"\x7f\"", "\"\xF0\x9F\x98\x80\"", "{\"a\":[true,false,null],\"b\":{}}",
                           "{\"a\":1,\"ab\":2}", "{\"z\":1,\"\xc3\xa9\":2}"}) {
    INFO(text);
    CHECK(is_canonical_json(text));
    CHECK(dumps_back(text));
  }
}

TEST_CASE("canonical JSON: a whole number with \".0\" is canonical up to 15 digits, as dump() writes it") {
  // The check takes such a number without reading it back; dump() agrees.
  Draw d{3};
  std::vector<std::string> texts = {"0.0", "-0.0", "1.0", "-1.0", "999999999999999.0", "-999999999999999.0",
                                    "1000000000000000.0", "9007199254740993.0", "00.0", "01.0", "1.00", "1.0e0",
                                    "1.0e+0", "1.0E1", "123456789012345.0", "1234567890123456.0"};
  for (int k = 0; k < 20000; ++k) {
    std::string digits = std::to_string(1 + d.below(9));
    for (std::size_t n = d.below(18); n > 0; --n) digits += static_cast<char>('0' + d.below(10));
    texts.push_back((d.below(2) ? "-" : "") + digits + ".0");
  }
  std::size_t accepted = 0;
  for (const std::string& t : texts) {
    INFO(t);
    CHECK(is_canonical_json(t) == dumps_back(t));
    const std::string in_object = "{\"a\":" + t + ",\"b\":[" + t + "]}";
    CHECK(is_canonical_json(in_object) == dumps_back(in_object));
    if (is_canonical_json(t)) ++accepted;
  }
  CHECK(accepted > 10000);
  CHECK(accepted < texts.size() - 2500);  // the 16-digit and longer ones (about one in six) are refused
}

TEST_CASE("canonical JSON: the top-level members of an object, with their values' texts") {
  std::vector<JsonMember> members;
  REQUIRE(is_canonical_json(R"({"context":{"a":1},"max_tokens":200,"messages":[{"content":"x"}]})", &members));
  REQUIRE(members.size() == 3);
  CHECK(members[0].key == "context");
  CHECK(members[0].value == R"({"a":1})");
  CHECK(members[1].key == "max_tokens");
  CHECK(members[1].value == "200");
  CHECK(members[2].value == R"([{"content":"x"}])");
  // Too deep for the bounded parser: refused, as the parser refuses it.
  const std::string deep = std::string(600, '[') + std::string(600, ']');
  CHECK_FALSE(is_canonical_json(deep));
  CHECK_FALSE(dumps_back(deep));
}

TEST_CASE("canonical JSON: the value a text starts with, whatever follows it") {
  using arcmas::sdk::canonical_json_prefix;
  std::vector<JsonMember> members;
  const std::string context = R"({"alpha":0.5,"mode":"IDLE","zone":"below band"})";
  // What follows the value is not looked at: neither a member that would
  // make the whole refused nor text that is no JSON at all.
  for (const std::string& rest : {std::string(R"(,"b":1})"), std::string(" not json"), std::string()}) {
    INFO(rest);
    const std::string text = context + rest;  // the members point into it
    REQUIRE(canonical_json_prefix(text, &members) == context.size());
    REQUIRE(members.size() == 3);
    CHECK(members[0].key == "alpha");
    CHECK(members[0].value == "0.5");
    CHECK(members[2].value == R"("below band")");
  }
  CHECK(canonical_json_prefix("1.5,2") == 3);
  // A value that is not canonical is none, and its members are not to be used.
  for (const char* text : {R"({"b":1,"a":2},)", R"({"a": 1})", "1.50]", " {}", "", "{\"a\":1"}) {
    INFO(text);
    CHECK(canonical_json_prefix(text, &members) == 0);
  }
}

TEST_CASE("canonical JSON: a prefix whose reals may have any digits, for a reader of values") {
  using arcmas::sdk::canonical_json_prefix;
  using arcmas::sdk::canonical_json_prefix_any_reals;
  std::vector<JsonMember> members;
  // Reals in forms dump() does not write are taken, with their text as it is.
  for (const char* real : {"1.50", "5e-1", "1E0", "0.1000000000000000055511151231257827", "1e400", "-0.0", "2.5"}) {
    const std::string text = std::string(R"({"alpha":)") + real + R"(,"mode":"IDLE"},"rest")";
    INFO(text);
    REQUIRE(canonical_json_prefix_any_reals(text, &members) == text.size() - 7);
    REQUIRE(members.size() == 2);
    CHECK(members[0].value == real);
    CHECK(canonical_json_prefix(text) == (dumps_back(text.substr(0, text.size() - 7)) ? text.size() - 7 : 0));
  }
  // Everything else is held to the canonical rules: keys in order, strings
  // as dump() escapes them, integers without "-0" or a leading zero.
  for (const char* text : {R"({"b":1.5,"a":2})", R"({"a": 1.5})", R"({"a":-0})", R"({"a":01})", R"({"a":"\/"})",
                           R"({"a":1.})", R"({"a":.5})", R"({"a":1e})", " {}", ""}) {
    INFO(text);
    CHECK(canonical_json_prefix_any_reals(text, &members) == 0);
  }
  // On what dump() writes, the two agree.
  Draw d{5};
  for (int k = 0; k < 2000; ++k) {
    const std::string text = random_value(d, 0).dump(-1, ' ', false, json::error_handler_t::replace);
    CHECK(canonical_json_prefix_any_reals(text) == canonical_json_prefix(text));
  }
}
