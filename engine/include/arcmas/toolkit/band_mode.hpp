/**
 * @file band_mode.hpp
 * @brief The three regimes of a banded constraint defender, written once.
 *
 * A constraint on a signal y with setpoint SP has a signed violation v,
 * positive on the unsafe side, and a proportional band PB around SP:
 *   IDLE       v < -PB/2   the constraint holds with margin
 *   ACTIVE     |v| <= PB/2 close to the limit (the band edges belong here)
 *   SATURATED  v > PB/2    clearly violated
 * Operator plugins use this to classify their own polls; the engine's
 * `mode_flips` metric uses it to classify a signal when no agent reports a
 * mode (an architecture without agents). Both must agree bit for bit, so
 * the expressions live here and nowhere else.
 */
#pragma once

#include <cmath>
#include <string_view>

namespace arcmas::sdk::band {

/** Which side of the setpoint is safe. */
enum class Constraint {
  lower,  ///< y >= SP is safe
  upper   ///< y <= SP is safe
};

/** Mode codes as they appear in a proposal and in the metrics. */
inline constexpr int kIdle = 0;
inline constexpr int kActive = 1;
inline constexpr int kSaturated = 2;

/** Signed violation: positive on the unsafe side of the setpoint. */
inline double violation(Constraint c, double y, double sp) {
  return c == Constraint::upper ? y - sp : sp - y;
}

/** The regime for violation @p v and proportional band @p pb. */
inline int mode_of(double v, double pb) {
  const double half = pb / 2.0;
  if (v < -half) return kIdle;
  if (v > half) return kSaturated;
  return kActive;
}

/** "IDLE", "ACTIVE", "SATURATED" (static storage), or nullptr for anything else. */
inline const char* mode_name(int mode) {
  switch (mode) {
    case kIdle:
      return "IDLE";
    case kActive:
      return "ACTIVE";
    case kSaturated:
      return "SATURATED";
    default:
      return nullptr;
  }
}

/** One letter per mode for history strings: I, A, S; '-' for none. */
inline char mode_letter(int mode) {
  switch (mode) {
    case kIdle:
      return 'I';
    case kActive:
      return 'A';
    case kSaturated:
      return 'S';
    default:
      return '-';
  }
}

/** The code of a mode name, or -1 if it is not one. */
inline int mode_code(std::string_view name) {
  if (name == "IDLE") return kIdle;
  if (name == "ACTIVE") return kActive;
  if (name == "SATURATED") return kSaturated;
  return -1;
}

/** An ACTIVE intensity in [0, 1] (how far from u_idle towards u_saturate)
 *  as the whole percent an answer carries: to nearest, halves away from
 *  zero, clipped to 0..100. A prompt that shows the rule's alpha as a
 *  percent and a stand-in that answers with it must round alike, so the
 *  rounding lives here. */
inline int intensity_percent(double intensity) {
  if (!(intensity > 0.0)) return 0;  // NaN too
  if (intensity >= 1.0) return 100;
  return static_cast<int>(std::lround(intensity * 100.0));
}

}  // namespace arcmas::sdk::band
