// The router's request texts against nlohmann's own serialisation: the
// canonical text must hash and record as canonical_request() does, and the
// text with the timeout must be what dump() writes for the same document.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "arcmas/toolkit/request_hash.hpp"
#include "llm/request_text.hpp"

using nlohmann::json;

namespace {

void check_texts(const json& request, double timeout) {
  INFO(request.dump());
  const arcmas::RequestText text(request);
  CHECK(text.canonical() == arcmas::llm_request::canonical_request(request));
  json sent = request;
  sent["timeout_s"] = timeout;
  CHECK(text.with_timeout(timeout) == sent.dump());
}

}  // namespace

TEST_CASE("request texts equal dump() wherever timeout_s falls among the keys") {
  const std::vector<json> requests{
      json::object(),
      {{"model", "m"}},                                                                // every key before timeout_s
      {{"z", 1}},                                                                      // every key after it
      {{"temperature", 0.0}, {"top_p", 1}},                                            // around it: "te..." < "timeout_s" < "to..."
      {{"timeout", 3}, {"timeout_t", 4}, {"timeout_r", 5}},                            // near misses of the key itself
      {{"timeout_seconds", 1}, {"timeout_s_", {{"timeout_s", 2}}}, {"Timeout_s", 3}},  // longer, nested, upper case
      {{"\u00e9t\u00e9", 1}, {"a", 2}},                                                // a byte >= 0x80 sorts after every ASCII key
      {{std::string("k\0ey", 4), 1}, {"timeout_s\u0001", 2}},
      {{"max_tokens", 256},
       {"messages",
        {{{"role", "system"}, {"content", "Keep T >= 5 \u00b0C.\nQuote \" and backslash \\ and tab \t."}},
         {{"role", "user"}, {"content", std::string(5000, 'x') + "\u6e29\u5ea6"}}}},
       {"response_format", {{"type", "json_schema"}, {"schema", {{"type", "object"}}}}},
       {"temperature", 0.2},
       {"seed", 7}},
  };
  for (const json& r : requests)
    for (double timeout : {30.0, 0.25, 1e-7, 12345.678901234567, -0.0, std::nan(""), 1e300}) check_texts(r, timeout);
}

TEST_CASE("request texts refuse what the router never builds them from") {
  CHECK_THROWS(arcmas::RequestText(json::array({1, 2})));
  CHECK_THROWS(arcmas::RequestText(json{{"timeout_s", 3}}));
}
