/**
 * @file json_text.hpp
 * @brief Helpers for plugins that write their log records as JSON text.
 */
#pragma once

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace arcmas::sdk {

/** A double as a JSON number: the shortest text that reads back to the same
 *  value; null for NaN and infinities, which JSON cannot spell. */
inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/** json_number(@p v) appended to @p out, without a string of its own. */
inline void append_json_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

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

/** @p s as a JSON string, quoted and escaped as dump() writes it (for text
 *  known once, such as element names: quote it once, append it often). */
inline std::string quoted_json(std::string_view s) { return nlohmann::json(std::string(s)).dump(); }

}  // namespace arcmas::sdk
