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

/** @p s as a JSON string, quoted and escaped as dump() writes it (for text
 *  known once, such as element names: quote it once, append it often). */
inline std::string quoted_json(std::string_view s) { return nlohmann::json(std::string(s)).dump(); }

}  // namespace arcmas::sdk
