#include "config/limits.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

namespace {

// "5 GB", "512MiB", "1e9 B": a number and a unit, SI or binary.
std::optional<double> size_of_text(const std::string& text) {
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end == text.data()) return std::nullopt;
  std::size_t i = static_cast<std::size_t>(end - text.data());
  while (i < text.size() && text[i] == ' ') ++i;
  static const std::pair<const char*, double> kUnits[] = {
      {"", 1},       {"B", 1},          {"kB", 1e3},       {"KB", 1e3},       {"MB", 1e6},
      {"GB", 1e9},   {"TB", 1e12},      {"KiB", 1024.0},   {"MiB", 1048576.0}, {"GiB", 1073741824.0},
      {"PB", 1e15},  {"EB", 1e18},      {"TiB", 1099511627776.0}};
  const std::string unit = text.substr(i);
  for (const auto& [name, factor] : kUnits)
    if (unit == name) return value * factor;
  return std::nullopt;
}

}  // namespace

Limits read_limits(const Document& doc, const std::string& pointer, bool plan_only) {
  Limits l;
  nlohmann::json::json_pointer p(pointer);
  if (!doc.json.contains(p)) return l;
  const nlohmann::json& given = doc.json.at(p);
  if (!given.is_object()) throw ConfigError(locate(doc.map, pointer, "expected a map of limits, got " + given.dump()));
  struct Key {
    const char* name;
    double Budget::*field;
    bool plan;
    bool size;
  };
  static const Key kKeys[] = {{"run_samples", &Budget::samples, false, false},
                              {"run_llm_calls", &Budget::llm_calls, false, false},
                              {"run_bytes", &Budget::bytes, false, true},
                              {"plan_samples", &Budget::samples, true, false},
                              {"plan_llm_calls", &Budget::llm_calls, true, false},
                              {"plan_bytes", &Budget::bytes, true, true}};
  for (const auto& [key, v] : given.items()) {
    const std::string at = child_pointer(pointer, key);
    const Key* k = nullptr;
    for (const auto& candidate : kKeys)
      if (key == candidate.name && (candidate.plan || !plan_only)) k = &candidate;
    if (!k)
      throw ConfigError(locate(doc.map, at,
                               plan_only ? "unknown limit; expected one of plan_samples, plan_llm_calls, plan_bytes "
                                           "(a run's limits are its scenario's, or the campaign's set:)"
                                         : "unknown limit; expected one of run_samples, run_llm_calls, run_bytes, "
                                           "plan_samples, plan_llm_calls, plan_bytes"));
    std::optional<double> value;
    if (v.is_number()) value = v.get<double>();
    if (k->size && v.is_string()) value = size_of_text(v.get<std::string>());
    if (!value || !std::isfinite(*value) || *value <= 0)
      throw ConfigError(locate(doc.map, at,
                               k->size ? "expected a positive size, a number of bytes or a string such as \"5 GB\" "
                                         "or \"512 MiB\", got " + v.dump()
                                       : "expected a positive number, got " + v.dump()));
    Budget& limit = k->plan ? l.plan : l.run;
    limit.*(k->field) = *value;
  }
  return l;
}

double limit_above(double estimate) {
  const double v = estimate * 1.5;
  if (!(v > 0)) return 1;
  const double unit = std::pow(10.0, std::floor(std::log10(v)) - 1);
  return std::ceil(v / unit) * unit;
}

std::string bytes_text(double bytes) {
  static const char* kUnits[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  std::size_t u = 0;
  while (bytes >= 999.5 && u + 1 < std::size(kUnits)) {
    bytes /= 1000;
    ++u;
  }
  if (u == 0) return fmt::format("{:.0f} B", bytes);
  std::string number = bytes < 9.95 ? fmt::format("{:.1f}", bytes) : fmt::format("{:.0f}", bytes);
  if (number.size() > 2 && number.compare(number.size() - 2, 2, ".0") == 0) number.resize(number.size() - 2);
  return number + " " + kUnits[u];
}

std::string count_text(double count) {
  if (count < 1e7) return fmt::format("{:.0f}", count);
  return fmt::format("{:.2g}", count);
}

}  // namespace arcmas
