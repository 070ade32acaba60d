/**
 * @file pi_block.hpp
 * @brief The parallel PI block with back-calculation anti-windup, and the
 *        few parameter helpers every PI-based plugin shares.
 *
 * The multi-agent path (the "pi" operator + an orchestrator) and the
 * monolithic controller both run this very code, so the two architectures
 * do the same floating-point operations in the same order and produce
 * byte-identical trajectories. Do not "simplify" the expressions below
 * (e.g. by precomputing Kc/Ti) without changing every user at once.
 */
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "arcmas/params.hpp"
#include "arcmas/toolkit/signal_value.hpp"
#include "arcmas/units.hpp"

namespace arcmas::plugins {

/** u = Kc*e + I, with I integrated after the applied MV is known. */
class PiBlock {
 public:
  PiBlock() = default;
  PiBlock(double Kc, double Ti, double Tt, double dt, double I0 = 0.0)
      : Kc_(Kc), Ti_(Ti), Tt_(Tt), dt_(dt), I_(I0) {}

  /** The unclipped request for setpoint @p sp and measurement @p y. */
  double propose(double sp, double y) {
    e_ = sp - y;
    u_raw_ = Kc_ * e_ + I_;
    return u_raw_;
  }

  /** Integrate one step, given the MV value actually applied after selection. */
  void applied(double u_act) { I_ += dt_ * (Kc_ / Ti_ * e_ + (u_act - u_raw_) / Tt_); }

  void set_integrator(double I) { I_ = I; }

  double Kc() const { return Kc_; }
  double Ti() const { return Ti_; }
  double Tt() const { return Tt_; }
  double dt() const { return dt_; }
  double integrator() const { return I_; }
  double error() const { return e_; }
  double u_raw() const { return u_raw_; }

 private:
  double Kc_{0.0}, Ti_{1.0}, Tt_{1.0}, dt_{0.0};
  double I_{0.0};
  double e_{0.0};
  double u_raw_{0.0};
};

/** A time constant in seconds: a number of seconds or a string like "334 s".
 *  A plain number is taken as is; a string is parsed to microseconds and
 *  divided (correctly rounded) by 1e6, so 334 and "334 s" give the same
 *  double. Must be > 0. */
inline double pi_time_constant_s(const sdk::Params& p, const std::string& key) {
  const auto& v = p.raw().at(key);
  double s = 0.0;
  if (v.is_number()) {
    s = v.get<double>();
  } else {
    s = static_cast<double>(p.duration(key)) / 1e6;  // throws on a malformed string
  }
  if (!(s > 0)) throw sdk::ParamError(p.path(key), "must be > 0 s, got " + v.dump());
  return s;
}

inline double pi_time_constant_s(const sdk::Params& p, const std::string& key,
                                 double fallback_s) {
  return p.has(key) ? pi_time_constant_s(p, key) : fallback_s;
}

/** A PI setpoint: a constant or a scheduled signal. */
using PiSetpoint = sdk::SignalValue;

}  // namespace arcmas::plugins
