#pragma once

#include <string>

namespace arcmas {

/** A wall-clock duration of @p seconds, rounded to the second, as M:SS below
 *  an hour and H:MM:SS from an hour on (e.g. "4:05", "27:03:09"). */
std::string clock_text(double seconds);

/** "ETA H:MM:SS" for work of which the fraction @p done (0..1] took
 *  @p elapsed_s, assuming the rest goes at the same rate; "ETA --:--" while
 *  nothing is done yet. */
std::string eta_text(double elapsed_s, double done);

}  // namespace arcmas
