// The signals a plant declares, one row each, as `arcmas describe` shows
// them: name, category (state, output, input, disturbance, schedule), unit, range
// and nominal value. Read from the plant's describe() with the same readers
// the assembly uses, so that what is shown is what a run would take; the
// schedules come from a scenario, since a plant has none of its own.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

struct SignalRow {
  std::string name;
  std::string category;  // "state", "output", "input", "disturbance" or "schedule"
  std::string unit;
  std::string range;    // "0 to 100", "≥ 0", "" when none is declared
  std::string nominal;  // "" when none is declared
};

/** The rows of @p described (a plant's describe()), states, then inputs,
 *  then disturbances, then @p schedules. std::runtime_error naming
 *  @p plugin where the description is malformed, as the assembly's. */
std::vector<SignalRow> signal_rows(const nlohmann::json& described, const std::string& plugin,
                                   const std::vector<std::string>& schedules = {});

}  // namespace arcmas
