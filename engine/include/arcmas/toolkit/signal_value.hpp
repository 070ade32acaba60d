/**
 * @file signal_value.hpp
 * @brief A parameter that is either a constant or the name of a signal the
 *        plugin reads from every observation (e.g. a setpoint that a
 *        scenario schedules).
 */
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "arcmas/context.hpp"
#include "arcmas/params.hpp"

namespace arcmas::sdk {

class SignalValue {
 public:
  SignalValue() = default;
  /** Read @p key of @p p (a number or a signal name), or the signal
   *  @p fallback_signal if the key is absent. */
  SignalValue(const Params& p, const std::string& key, const std::string& fallback_signal,
              const Context& ctx) {
    const nlohmann::json v = p.has(key) ? p.raw().at(key) : nlohmann::json(fallback_signal);
    if (v.is_number()) {
      value_ = v.get<double>();
    } else if (v.is_string()) {
      signal_ = v.get<std::string>();
      index_ = ctx.signal_index(signal_, p.path(key));
      from_signal_ = true;
    } else {
      throw ParamError(p.path(key), "expected a number or a signal name, got " + v.dump());
    }
  }
  /** The value now, given the observation's signal vector. */
  double value(const double* signals) const { return from_signal_ ? signals[index_] : value_; }
  bool from_signal() const { return from_signal_; }
  const std::string& signal() const { return signal_; }

 private:
  bool from_signal_{false};
  double value_{0.0};
  std::string signal_;
  std::size_t index_{0};
};

}  // namespace arcmas::sdk
