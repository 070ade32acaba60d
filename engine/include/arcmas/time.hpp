/**
 * @file time.hpp
 * @brief Simulated time: an integer count of microseconds.
 */
#pragma once

#include <cmath>
#include <cstdint>

namespace arcmas {

/** Simulated time in microseconds. Periods are exact multiples of it, so no
 *  floating error accumulates over a run. */
using SimTime = std::int64_t;

inline constexpr SimTime kMicrosPerSecond = 1'000'000;

/** Seconds (as a double, for the plant and the control laws). */
constexpr double to_seconds(SimTime t_us) { return static_cast<double>(t_us) * 1e-6; }

/** Seconds as simulated time, rounded to the nearest microsecond. */
inline SimTime seconds_to_simtime(double seconds) {
  return static_cast<SimTime>(std::llround(seconds * 1e6));
}

}  // namespace arcmas
