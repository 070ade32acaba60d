/**
 * @file json_text.hpp
 * @brief Helpers for plugins that write their log records as JSON text.
 */
#pragma once

#include <charconv>
#include <cmath>
#include <string>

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

}  // namespace arcmas::sdk
