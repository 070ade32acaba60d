// Where a plant is linearised: its states, inputs and disturbances at one
// instant. The plant is the scenario's, built as a run builds it (its
// params, actuator lags and disturbance profiles). With nothing held the
// point is the scenario's initial state (t = 0, as a run starts); with MVs
// or disturbances held (`--at u1=50`), every plant state is solved for the
// steady state under them, the other inputs and disturbances at their
// t = 0 values.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "plant/plant_system.hpp"
#include "plant/profile.hpp"
#include "plugin/plugin_instance.hpp"
#include "sim/initial_state.hpp"
#include "sim/signal_info.hpp"

namespace arcmas::design {

/** One `--at name=value`: an MV or a disturbance held at a value. */
struct HeldValue {
  std::string name;
  double value{0.0};

  /** "u1=50" (spaces around either part allowed); std::invalid_argument
   *  naming the text otherwise. */
  static HeldValue parse(const std::string& text);
};

/** The plant under a point's disturbances, each held at its value, with
 *  the commands at the point's inputs, and the state it sits in there
 *  (each lag state at its command). */
struct HeldPlant {
  std::vector<std::unique_ptr<Profile>> profiles;  ///< what the system reads its disturbances from
  std::unique_ptr<PlantSystem> system;
  std::vector<double> x0, u0;
};

/** A signal's name, unit and value at the point. */
struct PointValue {
  std::string name, unit;
  double value{0.0};
};

class OperatingPoint {
 public:
  /** The plant of @p scenario at its initial state (@p held empty) or at
   *  the steady state under @p held. ConfigError, located in the scenario,
   *  on a bad scenario; ConfigError naming the `--at` on a name that is no
   *  input or disturbance of the plant (a state's name is told apart: a
   *  state is solved, not held), a value twice, an MV outside its range, or
   *  no steady state under the values held. */
  static OperatingPoint of_scenario(const std::filesystem::path& scenario, const std::vector<HeldValue>& held);

  const std::string& plugin() const { return plugin_; }
  const std::string& scenario_name() const { return scenario_name_; }
  /** True for a steady state solved under held values; false for the
   *  scenario's initial state. */
  bool solved() const { return solved_; }
  const std::vector<HeldValue>& held() const { return held_; }

  const std::vector<PointValue>& states() const { return states_; }
  const std::vector<PointValue>& inputs() const { return inputs_; }
  const std::vector<PointValue>& disturbances() const { return disturbances_; }
  const std::vector<StateDescription>& state_descriptions() const;
  const std::vector<InputInfo>& input_infos() const;
  /** Per input, the actuator lag the scenario declares [s] (0: none). */
  const std::vector<double>& lags_s() const { return lags_s_; }
  /** The largest |dx_i/dt| / scale_i over the plant states [1/s]: about
   *  zero at a steady state, not so at an initial state given by hand. */
  double residual() const { return residual_; }
  /** The state whose derivative gives residual(). */
  const std::string& residual_state() const { return residual_state_; }

  /** The plant at this point as a system to integrate (a step test's
   *  start), with the scenario's actuator lags or without them. */
  HeldPlant held_plant(bool lags) const;

  /** The plant itself, for derivatives and its Jacobian at this point. */
  const PlantInstance& plant() const;

  /** One line: "C = 1036.13 ppm, T = 3.38 degC; u1 = 50 %, u2 = 0 %; T_out = -4 degC, ...". */
  std::string text() const;
  /** {"source", "held", "states", "inputs", "disturbances", "residual"}:
   *  each signal as {"value", "unit"}, in the plant's order. */
  nlohmann::json to_json() const;

 private:
  struct Parts;  // the loader, the scenario's document and its assembly, kept alive together
  std::shared_ptr<Parts> parts_;
  std::string plugin_, scenario_name_;
  bool solved_{false};
  std::vector<HeldValue> held_;
  std::vector<PointValue> states_, inputs_, disturbances_;
  std::vector<double> lags_s_;
  double residual_{0.0};
  std::string residual_state_;
};

}  // namespace arcmas::design
