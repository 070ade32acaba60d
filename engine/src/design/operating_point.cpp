#include "design/operating_point.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "arcmas/schema_defaults.hpp"
#include "arcmas/time.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/run_config.hpp"
#include "config/schema_dir.hpp"
#include "design/names.hpp"
#include "plant/plant_system.hpp"
#include "plant/profile.hpp"
#include "plugin/plugin_loader.hpp"
#include "sim/assembly.hpp"

namespace arcmas::design {

namespace fs = std::filesystem;

namespace {

std::string unit_suffix(const std::string& unit) { return unit.empty() || unit == "-" ? "" : " " + unit; }

std::string held_text(const std::vector<HeldValue>& held) {
  std::vector<std::string> parts;
  for (const auto& h : held) parts.push_back(fmt::format("{}={:g}", h.name, h.value));
  return fmt::format("--at {}", fmt::join(parts, " --at "));
}

}  // namespace

HeldValue HeldValue::parse(const std::string& text) {
  const auto eq = text.find('=');
  const std::string name = eq == std::string::npos ? "" : trimmed(text.substr(0, eq));
  const std::string number = eq == std::string::npos ? "" : trimmed(text.substr(eq + 1));
  char* end = nullptr;
  const double value = number.empty() ? std::nan("") : std::strtod(number.c_str(), &end);
  if (name.empty() || number.empty() || end == nullptr || *end != '\0' || !std::isfinite(value))
    throw std::invalid_argument(
        fmt::format("--at '{}': expected NAME=NUMBER, an input or a disturbance of the plant and a finite value", text));
  return {name, value};
}

namespace {

// The plant under disturbances held at @p d, commands @p u.
HeldPlant hold(const PlantInstance& plant, std::size_t n_states, const std::vector<double>& lags_s,
               const std::vector<std::string>& disturbance_names, const std::vector<double>& d,
               const std::vector<double>& u) {
  HeldPlant out;
  std::vector<const Profile*> dist;
  for (std::size_t j = 0; j < d.size(); ++j) {
    out.profiles.push_back(Profile::parse(nlohmann::json(d[j]), "/disturbances/" + disturbance_names[j]));
    dist.push_back(out.profiles.back().get());
  }
  out.system = std::make_unique<PlantSystem>(plant, n_states, lags_s, dist, plant.has_jacobian());
  out.system->set_commands(u);
  out.u0 = u;
  return out;
}

}  // namespace

struct OperatingPoint::Parts {
  // Declared in the order they must be built; destroyed in reverse, so the
  // plugins' instances go before the libraries that hold their code.
  PluginLoader loader;
  Document doc;
  std::unique_ptr<Assembly> assembly;
  HeldPlant held;  // the plant under the point's inputs and disturbances, lags included
};

const std::vector<StateDescription>& OperatingPoint::state_descriptions() const {
  return parts_->assembly->state_descriptions;
}
const std::vector<InputInfo>& OperatingPoint::input_infos() const { return parts_->assembly->inputs; }
const PlantInstance& OperatingPoint::plant() const { return *parts_->assembly->plant; }

HeldPlant OperatingPoint::held_plant(bool lags) const {
  std::vector<double> d, u, lag_s = lags_s_;
  std::vector<std::string> names;
  for (const auto& v : disturbances_) {
    names.push_back(v.name);
    d.push_back(v.value);
  }
  for (const auto& v : inputs_) u.push_back(v.value);
  if (!lags) std::fill(lag_s.begin(), lag_s.end(), 0.0);
  HeldPlant out = hold(plant(), states_.size(), lag_s, names, d, u);
  for (const auto& s : states_) out.x0.push_back(s.value);
  out.x0.resize(out.system->size(), 0.0);
  for (std::size_t i = 0; i < u.size(); ++i)
    if (out.system->lag_index(i) >= 0) out.x0[static_cast<std::size_t>(out.system->lag_index(i))] = u[i];
  return out;
}

OperatingPoint OperatingPoint::of_scenario(const fs::path& scenario, const std::vector<HeldValue>& held) {
  auto parts = std::make_shared<Parts>();
  parts->doc = load_yaml_file(scenario);
  Document& doc = parts->doc;
  const nlohmann::json schema = load_schema_file(schema_dir() / "scenario.schema.json");
  validate_against(doc, schema);
  if (!doc.json.contains("scenario"))
    throw ConfigError(locate(doc.map, "", "not a scenario: expected a top-level 'scenario' key"));
  sdk::fill_defaults(doc.json, schema);
  if (doc.json.contains("plugin_path"))
    for (std::size_t i = 0; i < doc.json.at("plugin_path").size(); ++i)
      parts->loader.add_search_dir(resolve_relative(doc, "/plugin_path/" + std::to_string(i),
                                                    doc.json.at("plugin_path").at(i).get<std::string>()));
  const RunConfig config = read_run_config(doc, ConfigPart::scenario);
  parts->assembly = std::make_unique<Assembly>(doc, config, parts->loader, ConfigPart::scenario);
  const Assembly& a = *parts->assembly;

  OperatingPoint p;
  p.plugin_ = config.plant_plugin;
  p.scenario_name_ = config.scenario;
  p.held_ = held;

  // The point's inputs and disturbances: the run's at t = 0, then the held ones.
  std::vector<double> u = a.initial_commands;
  std::vector<double> d;
  for (const auto& profile : a.disturbance_profiles) d.push_back(profile->value(0));
  std::vector<std::string> seen;
  for (const auto& h : held) {
    const std::string at = fmt::format("--at {}={:g}", h.name, h.value);
    if (index_in(seen, h.name) < seen.size())
      throw ConfigError(fmt::format("{}: '{}' is held twice; give each input or disturbance once", at, h.name));
    seen.push_back(h.name);
    if (const std::size_t i = index_in(a.input_names, h.name); i < a.input_names.size()) {
      const InputInfo& in = a.inputs[i];
      if (in.range_given && !(h.value >= in.min && h.value <= in.max))
        throw ConfigError(fmt::format("{}: outside the range of '{}', {:g} to {:g}{}", at, h.name, in.min, in.max,
                                      unit_suffix(in.signal.unit)));
      u[i] = h.value;
    } else if (const std::size_t j = index_in(a.disturbance_names, h.name); j < a.disturbance_names.size()) {
      d[j] = h.value;
    } else if (index_in(a.state_names, h.name) < a.state_names.size()) {
      throw ConfigError(fmt::format(
          "{}: '{}' is a state of plant '{}'; a state is solved for the steady state, not held (--at takes an "
          "input: {}; or a disturbance: {})",
          at, h.name, p.plugin_, joined(a.input_names), joined(a.disturbance_names)));
    } else {
      throw ConfigError(fmt::format("{}: unknown name '{}'; plant '{}' has the inputs {} and the disturbances {}", at,
                                    h.name, p.plugin_, joined(a.input_names), joined(a.disturbance_names)));
    }
  }

  // The lags of the scenario; at a point they sit at their commands.
  std::vector<double> lags(a.input_names.size(), 0.0);
  for (std::size_t i = 0; i < lags.size(); ++i) {
    const auto it = config.actuators.find(a.input_names[i]);
    if (it != config.actuators.end()) lags[i] = to_seconds(it->second.lag);
  }
  parts->held = hold(*a.plant, a.state_names.size(), lags, a.disturbance_names, d, u);
  PlantSystem& system = *parts->held.system;

  std::vector<double> x;
  if (held.empty()) {
    x = a.initial_state;
  } else {
    p.solved_ = true;
    const std::vector<std::optional<double>> none(a.state_names.size());
    try {
      x = initial_state(system, a.state_descriptions, none, u, plant_has_steady_state(a.plant_description),
                        p.plugin_);
    } catch (const InitialStateError& e) {
      throw ConfigError(fmt::format("{}: no steady state to linearise at: {}", held_text(held), e.what()));
    }
  }

  // How far from steady the point is, each state against its own scale.
  std::vector<double> dxdt(system.size(), 0.0);
  system.rhs(0.0, x.data(), dxdt.data());
  for (std::size_t i = 0; i < a.state_names.size(); ++i) {
    const double r = std::fabs(dxdt[i]) / a.state_descriptions[i].scale;
    if (!(r <= p.residual_)) {
      p.residual_ = r;
      p.residual_state_ = a.state_names[i];
    }
  }

  const nlohmann::json& described = a.plant_description;
  for (std::size_t i = 0; i < a.state_names.size(); ++i)
    p.states_.push_back({a.state_names[i], a.state_descriptions[i].unit, x[i]});
  for (std::size_t i = 0; i < a.input_names.size(); ++i) p.inputs_.push_back({a.input_names[i], a.inputs[i].signal.unit, u[i]});
  const auto& dists = described.value("disturbances", nlohmann::json::array());
  for (std::size_t j = 0; j < a.disturbance_names.size(); ++j)
    p.disturbances_.push_back({a.disturbance_names[j], dists.at(j).value("unit", std::string{}), d[j]});
  p.lags_s_ = lags;
  p.parts_ = std::move(parts);
  return p;
}

std::string OperatingPoint::text() const {
  auto list = [](const std::vector<PointValue>& values) {
    std::vector<std::string> out;
    for (const auto& v : values) out.push_back(fmt::format("{} = {:.6g}{}", v.name, v.value, unit_suffix(v.unit)));
    return fmt::format("{}", fmt::join(out, ", "));
  };
  std::string line = list(states_) + "; " + list(inputs_);
  if (!disturbances_.empty()) line += "; " + list(disturbances_);
  return line;
}

nlohmann::json OperatingPoint::to_json() const {
  auto values = [](const std::vector<PointValue>& list) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& v : list) out[v.name] = {{"value", v.value}, {"unit", v.unit}};
    return out;
  };
  // nlohmann::json objects sort their keys; the plant's order is kept apart.
  auto order = [](const std::vector<PointValue>& list) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : list) out.push_back(v.name);
    return out;
  };
  nlohmann::json held = nlohmann::json::object();
  for (const auto& h : held_) held[h.name] = h.value;
  return {{"source", solved_ ? "steady state under the values held" : "the scenario's initial state (t = 0)"},
          {"held", held},
          {"states", values(states_)},
          {"inputs", values(inputs_)},
          {"disturbances", values(disturbances_)},
          {"order", {{"states", order(states_)}, {"inputs", order(inputs_)}, {"disturbances", order(disturbances_)}}},
          {"residual_per_s", residual_},
          {"residual_state", residual_state_}};
}

}  // namespace arcmas::design
