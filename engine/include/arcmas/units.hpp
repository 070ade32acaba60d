/**
 * @file units.hpp
 * @brief Durations written as a number of seconds or a quantity with a unit.
 *
 * Accepted: `120`, `120 s`, `2 min`, `20.5 h`, `1 d`, `500 ms`. The result is
 * rounded to the nearest microsecond.
 */
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>

#include "arcmas/time.hpp"

namespace arcmas {

/** Seconds per unit name, or nullopt for an unknown unit. */
inline std::optional<double> seconds_per_unit(std::string_view unit) {
  if (unit.empty() || unit == "s" || unit == "sec") return 1.0;
  if (unit == "ms") return 1e-3;
  if (unit == "min") return 60.0;
  if (unit == "h") return 3600.0;
  if (unit == "d") return 86400.0;
  return std::nullopt;
}

/** Parse "20.5 h" and the like; nullopt if the text is not a duration. */
inline std::optional<SimTime> parse_duration(std::string_view text) {
  std::string s(text);
  const char* begin = s.c_str();
  char* end = nullptr;
  double value = std::strtod(begin, &end);
  if (end == begin || !std::isfinite(value)) return std::nullopt;
  std::string_view rest(end);
  while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  while (!rest.empty() && rest.back() == ' ') rest.remove_suffix(1);
  auto factor = seconds_per_unit(rest);
  if (!factor) return std::nullopt;
  return static_cast<SimTime>(std::llround(value * *factor * 1e6));
}

/** A duration given as a plain number of seconds. */
inline SimTime seconds_to_simtime(double seconds) {
  return static_cast<SimTime>(std::llround(seconds * 1e6));
}

/** The pattern JSON Schemas use for a duration string. */
inline constexpr const char* kDurationPattern =
    R"(^\s*[-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?\s*(ms|s|sec|min|h|d)?\s*$)";

}  // namespace arcmas
