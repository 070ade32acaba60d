// What the plant's describe() says about each signal beyond its name: the
// unit, how agents print it in prompts, and for an input (an MV) the range
// it moves over. The agents, the metrics and the prompts take these from
// here instead of assuming anything about the plant.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

/** The {fmt} spec a signal is printed with when the plant gives none. */
inline constexpr const char* kDefaultSignalFormat = ".4g";

struct SignalInfo {
  std::string name;
  std::string unit;
  std::string format{kDefaultSignalFormat};  // a {fmt} spec without braces, e.g. ".1f"
};

struct InputInfo {
  SignalInfo signal;
  double min{0.0};
  double max{100.0};
  bool range_given{false};  // false: the plant said nothing, 0..100 is assumed (and nothing is clipped)
  /** The command the plant expects when a scenario gives the actuator no
   *  initial value (describe() "nominal"); none: the scenario must give one. */
  std::optional<double> nominal;
};

/** The format key of a describe() entry, checked against a number;
 *  std::runtime_error naming @p where when {fmt} refuses it. */
std::string read_signal_format(const nlohmann::json& entry, const std::string& where);

/** The plant's inputs: name, unit, format, min and max (defaults 0 and 100
 *  when both are absent), and the optional nominal command. Unknown keys, a
 *  range with one end, non-finite ends, min >= max, or a nominal that is not
 *  finite or lies outside the declared range are std::runtime_error naming
 *  the plant and input. */
std::vector<InputInfo> read_input_infos(const nlohmann::json& described, const std::string& plugin);

/** The plant's disturbances: name, unit, format (and a nominal the
 *  caller reads); unknown keys are std::runtime_error. */
std::vector<SignalInfo> read_disturbance_infos(const nlohmann::json& described, const std::string& plugin);

/** The plant's outputs (describe() "outputs", signals that are not states):
 *  name, unit, format, and an optional range min/max (kept for the signal
 *  table); unknown keys or a bad value are std::runtime_error. */
struct OutputInfo {
  SignalInfo signal;
  std::optional<double> min, max;
};
std::vector<OutputInfo> read_output_infos(const nlohmann::json& described, const std::string& plugin);

/** {"<signal>": {"unit", "format"}} as the contexts carry it. */
nlohmann::json signal_info_json(const std::vector<SignalInfo>& signals);
/** {"<mv>": {"unit", "format", "min", "max"}} as the contexts carry it. */
nlohmann::json mv_info_json(const std::vector<InputInfo>& inputs);

}  // namespace arcmas
