// A time profile for a disturbance or a schedule signal, parsed from YAML:
//   3.5                                   constant
//   {constant: 3.5}
//   {staircase: {step: 4000 s, levels: [0, -5, ...]}}   last level held
//   {knots: [[0 h, -5], [6 h, 2]]}        piecewise-linear, ends held
//   {steps: [[0, 50], [3 h, 40]]}         piecewise-constant changes
//   {pulse: {start: 6 h, duration: 2 h, amplitude: 0.01}}  0 outside
//   {sum: [profile, ...]}
// Any object form may add `repeat: 1 d` (value(t) = inner(t mod period)).
// Before t = 0 (a warm-up) every profile holds its t = 0 value.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/time.hpp"

namespace arcmas {

class Profile {
 public:
  virtual ~Profile() = default;
  /** The value at @p t_us (seconds resolution is not assumed). */
  double value(SimTime t_us) const { return do_value(t_us < 0 ? 0 : t_us); }
  /** Times in (0, end) where the value or its slope jumps: the integrator
   *  must stop and re-initialise there. Sorted, unique. */
  std::vector<SimTime> breakpoints(SimTime end) const;
  /** True if the profile is piecewise constant (its value can be cached
   *  between breakpoints). */
  virtual bool piecewise_constant() const = 0;

  /** Parse @p spec; throws KeyError at @p pointer (or below it). */
  static std::unique_ptr<Profile> parse(const nlohmann::json& spec, const std::string& pointer);

 protected:
  virtual double do_value(SimTime t_us) const = 0;
  /** Breakpoints of one period of the profile in [0, horizon). */
  virtual void collect_breakpoints(SimTime horizon, std::vector<SimTime>& out) const = 0;
  friend class SumProfile;
  friend class RepeatProfile;
};

}  // namespace arcmas
