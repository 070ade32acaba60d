// The state a run starts from. Each plant state is given (plant.initial)
// or solved: the solved ones by Newton on their own derivatives with the
// given ones held, the actuator lags at their t = 0 commands. A solved
// state must converge against its own scale (not the largest state's) and
// lie within the bounds the plant declares; otherwise the caller reports a
// located error that suggests plant.initial.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "plant/plant_system.hpp"

namespace arcmas {

/** A plant state as describe() gives it: {"name", "unit", "guess",
 *  "scale", "min", "max", "format"}, all but the name optional. */
struct StateDescription {
  std::string name, unit;
  std::string format;  // how prompts print it (signal_info.hpp)
  double guess{0.0};   // where the steady-state solve starts
  double scale{1.0};   // its typical size: convergence is judged against it
  std::optional<double> min, max;
};

/** The states of @p described ("states" of a plant's describe()). Throws
 *  std::runtime_error naming @p plugin on an unknown key or a bad value. */
std::vector<StateDescription> read_state_descriptions(const nlohmann::json& described, const std::string& plugin);

/** Whether the plant may be solved for a steady state (describe()'s
 *  "steady_state", true unless it says false). */
bool plant_has_steady_state(const nlohmann::json& described);

/** A problem with the initial state, for the caller to locate. */
class InitialStateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/** The initial state (plant states, then lag states at @p commands): each
 *  state given in @p given is used as it is, the others are solved. When
 *  some are to be solved and @p solvable is false, or Newton does not
 *  converge, or a solved state lies outside its bounds: InitialStateError. */
std::vector<double> initial_state(PlantSystem& system, const std::vector<StateDescription>& states,
                                  const std::vector<std::optional<double>>& given, const std::vector<double>& commands,
                                  bool solvable, const std::string& plugin);

}  // namespace arcmas
