/**
 * @file duration.hpp
 * @brief Durations as a document writes them: a number of seconds or a
 *        quantity with a unit.
 *
 * Accepted: `120`, `120 s`, `2 min`, `20.5 h`, `1 d`, `500 ms`. The result is
 * rounded to the nearest microsecond. The engine (run document, profiles)
 * and sdk::Params read durations with these functions only, so every key
 * that takes a duration accepts the same forms.
 */
#pragma once

#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "arcmas/time.hpp"

namespace arcmas::sdk {

/** Seconds per unit name, or nullopt for an unknown unit. */
inline std::optional<double> seconds_per_unit(std::string_view unit) {
  if (unit.empty() || unit == "s" || unit == "sec") return 1.0;
  if (unit == "ms") return 1e-3;
  if (unit == "min") return 60.0;
  if (unit == "h") return 3600.0;
  if (unit == "d") return 86400.0;
  return std::nullopt;
}

/** The longest duration the microsecond time base holds [s] (about 292 000
 *  years); a longer one would wrap around to a negative time. */
inline constexpr double kMaxDurationSeconds = 9.2e12;

/** The seconds "20.5 h" and the like stand for, before rounding to the time
 *  base; nullopt if the text is not a duration. */
inline std::optional<double> duration_text_seconds(std::string_view text) {
  // strtod needs a terminated string; a string_view need not be one.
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
  return value * *factor;
}

/** Parse "20.5 h" and the like; nullopt if the text is not a duration. */
inline std::optional<SimTime> parse_duration(std::string_view text) {
  const auto seconds = duration_text_seconds(text);
  if (!seconds || std::fabs(*seconds) > kMaxDurationSeconds) return std::nullopt;
  return static_cast<SimTime>(std::llround(*seconds * 1e6));
}

/** A duration value: a number (seconds) or a string parse_duration()
 *  accepts; nullopt for anything else. Signs are the caller's to check. */
inline std::optional<SimTime> duration_value(const nlohmann::json& value) {
  if (value.is_number()) {
    const double seconds = value.get<double>();
    if (!std::isfinite(seconds) || std::fabs(seconds) > kMaxDurationSeconds) return std::nullopt;
    return seconds_to_simtime(seconds);
  }
  if (value.is_string()) return parse_duration(value.get<std::string>());
  return std::nullopt;
}

/** The complaint about @p value when duration_value() refused it;
 *  @p examples are the forms shown, chosen to suit the key's scale. */
inline std::string not_a_duration(const nlohmann::json& value,
                                  std::string_view examples = "60, \"2 min\" or \"1.5 h\"") {
  std::optional<double> seconds;
  if (value.is_number()) seconds = value.get<double>();
  if (value.is_string()) seconds = duration_text_seconds(value.get<std::string>());
  if (seconds && std::isfinite(*seconds) && std::fabs(*seconds) > kMaxDurationSeconds)
    return value.dump() + " is beyond the microsecond time base; expected at most " +
           std::to_string(static_cast<long long>(kMaxDurationSeconds)) + " s (about 290 000 years)";
  return "expected a duration such as " + std::string(examples) + ", got " + value.dump();
}

/** The pattern JSON Schemas use for a duration string. */
inline constexpr const char* kDurationPattern =
    R"(^\s*[-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?\s*(ms|s|sec|min|h|d)?\s*$)";

}  // namespace arcmas::sdk
