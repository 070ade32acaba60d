#include "sim/initial_state.hpp"

#include "sim/signal_info.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace arcmas {

namespace {

// A solved state has converged when |dx/dt| is below this many of its
// scales per second, and below the floor in any case.
constexpr double kRelativeResidual = 1e-13;
constexpr double kAbsoluteResidual = 1e-15;
constexpr int kMaxIterations = 50;

std::optional<double> optional_number(const nlohmann::json& s, const char* key, const std::string& where) {
  if (!s.contains(key)) return std::nullopt;
  if (!s.at(key).is_number() || !std::isfinite(s.at(key).get<double>()))
    throw std::runtime_error(fmt::format("{}: '{}' must be a finite number, got {}", where, key, s.at(key).dump()));
  return s.at(key).get<double>();
}

}  // namespace

std::vector<StateDescription> read_state_descriptions(const nlohmann::json& described, const std::string& plugin) {
  std::vector<StateDescription> out;
  for (const auto& s : described.value("states", nlohmann::json::array())) {
    const std::string name = s.value("name", std::string{});
    const std::string where = fmt::format("plant '{}' state '{}'", plugin, name);
    for (const auto& [key, unused] : s.items())
      if (key != "name" && key != "unit" && key != "guess" && key != "scale" && key != "min" && key != "max" &&
          key != "format")
        throw std::runtime_error(fmt::format(
            "{}: unknown key '{}' in describe(); expected name, unit, guess, scale, "
            "min, max or format (the initial state is the scenario's plant.initial)",
            where, key));
    StateDescription d;
    d.name = name;
    d.unit = s.value("unit", std::string{});
    d.format = read_signal_format(s, where);
    d.guess = optional_number(s, "guess", where).value_or(0.0);
    d.scale = optional_number(s, "scale", where).value_or(std::max(1.0, std::fabs(d.guess)));
    if (!(d.scale > 0)) throw std::runtime_error(where + ": 'scale' must be above zero");
    d.min = optional_number(s, "min", where);
    d.max = optional_number(s, "max", where);
    if (d.min && d.max && !(*d.min <= *d.max))
      throw std::runtime_error(fmt::format("{}: 'min' ({}) is above 'max' ({})", where, *d.min, *d.max));
    out.push_back(std::move(d));
  }
  return out;
}

bool plant_has_steady_state(const nlohmann::json& described) {
  const auto it = described.find("steady_state");
  return it == described.end() || !it->is_boolean() || it->get<bool>();
}

std::vector<double> initial_state(PlantSystem& system, const std::vector<StateDescription>& states,
                                  const std::vector<std::optional<double>>& given, const std::vector<double>& commands,
                                  bool solvable, const std::string& plugin) {
  const std::size_t n = states.size(), N = system.size();
  std::vector<double> x(N, 0.0);
  for (std::size_t i = 0; i < commands.size(); ++i)
    if (system.lag_index(i) >= 0) x[static_cast<std::size_t>(system.lag_index(i))] = commands[i];
  std::vector<std::size_t> free;
  for (std::size_t i = 0; i < n; ++i) {
    if (given[i]) {
      x[i] = *given[i];
    } else {
      x[i] = states[i].guess;
      free.push_back(i);
    }
  }
  if (free.empty()) return x;
  std::string names;
  for (std::size_t i : free) names += (names.empty() ? "" : ", ") + states[i].name;
  if (!solvable)
    throw InitialStateError(fmt::format("plant '{}' has no steady state to solve for; give {} under plant.initial",
                                        plugin, names));

  // Newton on the free states' derivatives, the Jacobian by central
  // differences, so every plant gets the same treatment.
  const std::size_t m = free.size();
  std::vector<double> f(N), fp(N), fm(N);
  bool converged = false;
  for (int iter = 0; iter < kMaxIterations && !converged; ++iter) {
    system.rhs(0.0, x.data(), f.data());
    converged = true;
    for (std::size_t i : free)
      if (!(std::fabs(f[i]) <= kRelativeResidual * states[i].scale + kAbsoluteResidual)) converged = false;
    if (converged) break;
    Eigen::MatrixXd J(m, m);
    for (std::size_t c = 0; c < m; ++c) {
      const std::size_t j = free[c];
      const double h = 1e-6 * std::max(1.0, std::fabs(x[j]));
      auto xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      system.rhs(0.0, xp.data(), fp.data());
      system.rhs(0.0, xm.data(), fm.data());
      for (std::size_t r = 0; r < m; ++r)
        J(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = (fp[free[r]] - fm[free[r]]) / (2 * h);
    }
    Eigen::VectorXd rhs(m);
    for (std::size_t r = 0; r < m; ++r) rhs(static_cast<Eigen::Index>(r)) = -f[free[r]];
    const Eigen::VectorXd dx = J.fullPivLu().solve(rhs);
    for (std::size_t r = 0; r < m; ++r) x[free[r]] += dx(static_cast<Eigen::Index>(r));
  }
  for (std::size_t i : free)
    if (!std::isfinite(x[i])) converged = false;
  if (!converged)
    throw InitialStateError(fmt::format(
        "no steady state found for plant '{}' under the t = 0 inputs ({} solved from "
        "their guesses); give them under plant.initial",
        plugin, names));
  for (std::size_t i : free) {
    const auto& s = states[i];
    const std::string unit = s.unit.empty() || s.unit == "-" ? "" : " " + s.unit;
    if (s.min && x[i] < *s.min)
      throw InitialStateError(fmt::format(
          "the steady state of plant '{}' has {} = {:.6g}{}, below its minimum {}{}; "
          "give the initial state under plant.initial",
          plugin, s.name, x[i], unit, *s.min, unit));
    if (s.max && x[i] > *s.max)
      throw InitialStateError(fmt::format(
          "the steady state of plant '{}' has {} = {:.6g}{}, above its maximum {}{}; "
          "give the initial state under plant.initial",
          plugin, s.name, x[i], unit, *s.max, unit));
  }
  return x;
}

}  // namespace arcmas
