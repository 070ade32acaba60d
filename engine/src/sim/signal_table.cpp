#include "sim/signal_table.hpp"

#include <fmt/format.h>

#include "sim/initial_state.hpp"
#include "sim/signal_info.hpp"

namespace arcmas {

namespace {

std::string number(double v) { return fmt::format("{:g}", v); }

std::string range_text(const std::optional<double>& min, const std::optional<double>& max) {
  if (min && max) return number(*min) + " to " + number(*max);
  if (min) return "≥ " + number(*min);
  if (max) return "≤ " + number(*max);
  return "";
}

/** The "nominal" of the @p i-th entry of @p described's @p list, as written. */
std::string nominal_of(const nlohmann::json& described, const char* list, std::size_t i) {
  const auto& entries = described.value(list, nlohmann::json::array());
  if (i >= entries.size() || !entries[i].is_object() || !entries[i].contains("nominal")) return "";
  const auto& v = entries[i].at("nominal");
  return v.is_number() ? number(v.get<double>()) : v.dump();
}

}  // namespace

std::vector<SignalRow> signal_rows(const nlohmann::json& described, const std::string& plugin,
                                   const std::vector<std::string>& schedules) {
  std::vector<SignalRow> rows;
  for (const auto& s : read_state_descriptions(described, plugin))
    rows.push_back({s.name, "state", s.unit, range_text(s.min, s.max), ""});
  for (const auto& o : read_output_infos(described, plugin))
    rows.push_back({o.signal.name, "output", o.signal.unit, range_text(o.min, o.max), ""});
  const auto inputs = read_input_infos(described, plugin);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const auto& in = inputs[i];
    const std::string range = in.range_given ? range_text(in.min, in.max) : range_text(in.min, in.max) + " (assumed)";
    rows.push_back({in.signal.name, "input", in.signal.unit, range, nominal_of(described, "inputs", i)});
  }
  const auto disturbances = read_disturbance_infos(described, plugin);
  for (std::size_t j = 0; j < disturbances.size(); ++j)
    rows.push_back({disturbances[j].name, "disturbance", disturbances[j].unit, "",
                    nominal_of(described, "disturbances", j)});
  for (const auto& name : schedules) rows.push_back({name, "schedule", "", "", ""});
  return rows;
}

}  // namespace arcmas
