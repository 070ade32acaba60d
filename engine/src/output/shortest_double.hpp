// The text of a double as fmt's "{}" writes it (the shortest digits that
// read back to the same double, fixed notation for decimal exponents in
// [-4, 16), else d.ddde+XX), byte for byte, without fmt's general float
// writer: the digits come from fmt's own shortest-digit search (Dragonbox)
// and are laid out here directly. The trajectory writer spends most of its
// time on this; tests/test_shortest_double.cpp checks it against fmt.
#pragma once

namespace arcmas {

/** The longest text write_shortest produces ("-2.2250738585072014e-308"). */
constexpr int kShortestDoubleMax = 25;
/** The room write_shortest needs at its output: it copies digits in
 *  fixed-size pieces, and bytes past the returned end are scratch. */
constexpr int kShortestDoubleRoom = 48;

/** Write @p v at @p out (room for kShortestDoubleRoom chars); returns the end. */
char* write_shortest(double v, char* out);

/** write_shortest's text with its digits rounded to at most @p digits
 *  significant ones (halves away from zero, trailing zeros dropped), laid
 *  out by the same rules; @p digits <= 0: write_shortest. Lossy on purpose:
 *  the text no longer reads back to @p v. */
char* write_rounded(double v, int digits, char* out);

}  // namespace arcmas
