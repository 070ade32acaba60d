/**
 * @file units.hpp
 * @brief Durations written as a number of seconds or a quantity with a unit.
 *
 * The parser lives in arcmas/duration.hpp; these names keep code that
 * includes this header and calls them unqualified compiling.
 */
#pragma once

#include "arcmas/duration.hpp"
#include "arcmas/time.hpp"

namespace arcmas {

using sdk::kDurationPattern;
using sdk::parse_duration;
using sdk::seconds_per_unit;

}  // namespace arcmas
