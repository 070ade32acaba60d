// Counter-based measurement noise. The draw for signal s at sample time t is
// a pure function of (seed, s, t): no stream state, so two architectures with
// different cadences see the same noise at the same instants, and the result
// does not depend on any standard library's distribution code.
#pragma once

#include <cstdint>
#include <string_view>

#include "arcmas/time.hpp"

namespace arcmas {

/** SplitMix64's finaliser: a bijective 64-bit mixer. */
std::uint64_t mix64(std::uint64_t x);

/** FNV-1a of a signal name, so a signal's stream depends on its name only. */
std::uint64_t signal_key(std::string_view name);

/** A standard normal draw for (seed, key, t) by the Box-Muller transform. */
double gaussian(std::uint64_t seed, std::uint64_t key, SimTime t_us);

}  // namespace arcmas
