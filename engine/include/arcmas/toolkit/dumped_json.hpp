/**
 * @file dumped_json.hpp
 * @brief Text exactly as nlohmann::json's dump() writes it, for plugins that
 *        write a record by hand and must not change its bytes.
 *
 * Kept apart from json_text.hpp (plain shortest-digit numbers, no JSON
 * library) so that a plugin which needs only those does not compile the
 * library's serialiser in.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace arcmas::sdk {

/** @p v as nlohmann::json's dump() writes a double: the same digits, "0.0"
 *  for zero and a ".0" after a whole number, null for NaN and infinities.
 *  A record written by hand with it can equal record().dump() byte for
 *  byte, so a plugin's log does not change when it stops building JSON. */
inline void append_dumped_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[64];
  const char* end = nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(end - buf));
}

/** Append @p s as a JSON string, quoted and escaped as dump() writes it.
 *  ASCII is written here, a run of plain bytes at a time (dump() decodes
 *  UTF-8 at every byte, the larger share of a long prompt's cost); a text
 *  with any other byte goes through dump() itself, which throws
 *  nlohmann::json::type_error on invalid UTF-8. */
inline void append_quoted_json(std::string& out, std::string_view s) {
  if (std::any_of(s.begin(), s.end(), [](char c) { return static_cast<unsigned char>(c) >= 0x80; })) {
    out += nlohmann::json(std::string(s)).dump();
    return;
  }
  static constexpr char kHex[] = "0123456789abcdef";
  out.reserve(out.size() + s.size() + 2);
  out += '"';
  auto plain = [](char c) { return c != '"' && c != '\\' && static_cast<unsigned char>(c) >= 0x20; };
  for (std::size_t i = 0; i < s.size();) {
    std::size_t end = i;
    while (end < s.size() && plain(s[end])) ++end;
    out.append(s, i, end - i);
    if (end == s.size()) break;
    i = end + 1;
    const char c = s[end];
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        out += "\\u00";
        out += kHex[(c >> 4) & 0xF];
        out += kHex[c & 0xF];
    }
  }
  out += '"';
}

/** @p s as a JSON string, quoted and escaped as dump() writes it (for text
 *  known once, such as element names: quote it once, append it often). */
inline std::string quoted_json(std::string_view s) {
  std::string out;
  append_quoted_json(out, s);
  return out;
}

}  // namespace arcmas::sdk
