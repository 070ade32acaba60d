#include "sim/signal_info.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace arcmas {

namespace {

void check_keys(const nlohmann::json& entry, const std::vector<std::string>& allowed, const std::string& where) {
  for (const auto& [key, unused] : entry.items()) {
    bool known = false;
    for (const auto& a : allowed) known = known || key == a;
    if (!known)
      throw std::runtime_error(
          fmt::format("{}: unknown key '{}' in describe(); expected {}", where, key, fmt::join(allowed, ", ")));
  }
}

double finite_number(const nlohmann::json& entry, const char* key, const std::string& where) {
  const auto& v = entry.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw std::runtime_error(fmt::format("{}: '{}' must be a finite number, got {}", where, key, v.dump()));
  return v.get<double>();
}

SignalInfo read_common(const nlohmann::json& entry, const std::string& where) {
  SignalInfo s;
  s.name = entry.value("name", std::string{});
  if (entry.contains("unit")) {
    if (!entry.at("unit").is_string())
      throw std::runtime_error(fmt::format("{}: 'unit' must be a string, got {}", where, entry.at("unit").dump()));
    s.unit = entry.at("unit").get<std::string>();
  }
  s.format = read_signal_format(entry, where);
  return s;
}

}  // namespace

std::string read_signal_format(const nlohmann::json& entry, const std::string& where) {
  if (!entry.contains("format")) return kDefaultSignalFormat;
  const auto& f = entry.at("format");
  if (!f.is_string())
    throw std::runtime_error(fmt::format("{}: 'format' must be a {{fmt}} spec such as \".3g\", got {}", where, f.dump()));
  const std::string spec = f.get<std::string>();
  try {
    (void)fmt::format(fmt::runtime("{:" + spec + "}"), 0.0);
  } catch (const fmt::format_error& e) {
    throw std::runtime_error(
        fmt::format("{}: 'format' \"{}\" is not a {{fmt}} spec for a number ({})", where, spec, e.what()));
  }
  return spec;
}

std::vector<InputInfo> read_input_infos(const nlohmann::json& described, const std::string& plugin) {
  std::vector<InputInfo> out;
  for (const auto& e : described.value("inputs", nlohmann::json::array())) {
    const std::string where = fmt::format("plant '{}' input '{}'", plugin, e.value("name", std::string{}));
    check_keys(e, {"name", "unit", "min", "max", "nominal", "format"}, where);
    InputInfo in;
    in.signal = read_common(e, where);
    const bool has_min = e.contains("min"), has_max = e.contains("max");
    if (has_min != has_max)
      throw std::runtime_error(fmt::format("{}: give both 'min' and 'max' of the input's range, or neither", where));
    if (has_min) {
      in.min = finite_number(e, "min", where);
      in.max = finite_number(e, "max", where);
      in.range_given = true;
      if (!(in.min < in.max))
        throw std::runtime_error(fmt::format("{}: 'min' ({}) must be below 'max' ({})", where, in.min, in.max));
    }
    if (e.contains("nominal")) {
      in.nominal = finite_number(e, "nominal", where);
      if (in.range_given && !(*in.nominal >= in.min && *in.nominal <= in.max))
        throw std::runtime_error(fmt::format("{}: 'nominal' ({}) must lie within its range {} to {}", where,
                                             *in.nominal, in.min, in.max));
    }
    out.push_back(std::move(in));
  }
  return out;
}

std::vector<SignalInfo> read_disturbance_infos(const nlohmann::json& described, const std::string& plugin) {
  std::vector<SignalInfo> out;
  for (const auto& e : described.value("disturbances", nlohmann::json::array())) {
    const std::string where = fmt::format("plant '{}' disturbance '{}'", plugin, e.value("name", std::string{}));
    check_keys(e, {"name", "unit", "nominal", "format"}, where);
    out.push_back(read_common(e, where));
  }
  return out;
}

std::vector<OutputInfo> read_output_infos(const nlohmann::json& described, const std::string& plugin) {
  std::vector<OutputInfo> out;
  for (const auto& e : described.value("outputs", nlohmann::json::array())) {
    if (!e.is_object() || !e.contains("name") || !e.at("name").is_string() || e.at("name").get<std::string>().empty())
      throw std::runtime_error(
          fmt::format("plant '{}': each entry of describe() \"outputs\" needs a \"name\", got {}", plugin, e.dump()));
    const std::string where = fmt::format("plant '{}' output '{}'", plugin, e.at("name").get<std::string>());
    check_keys(e, {"name", "unit", "format", "min", "max"}, where);
    OutputInfo o;
    o.signal = read_common(e, where);
    if (e.contains("min")) o.min = finite_number(e, "min", where);
    if (e.contains("max")) o.max = finite_number(e, "max", where);
    if (o.min && o.max && !(*o.min < *o.max))
      throw std::runtime_error(fmt::format("{}: 'min' ({}) must be below 'max' ({})", where, *o.min, *o.max));
    out.push_back(std::move(o));
  }
  return out;
}

nlohmann::json signal_info_json(const std::vector<SignalInfo>& signals) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& s : signals) out[s.name] = {{"unit", s.unit}, {"format", s.format}};
  return out;
}

nlohmann::json mv_info_json(const std::vector<InputInfo>& inputs) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& in : inputs)
    out[in.signal.name] = {{"unit", in.signal.unit}, {"format", in.signal.format}, {"min", in.min}, {"max", in.max}};
  return out;
}

}  // namespace arcmas
