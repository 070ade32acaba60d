// design/generate: the selector rule and the rounding the generated gains go through.
#include <catch2/catch.hpp>

#include <string>

#include "design/generate.hpp"

using arcmas::design::round_to;
using arcmas::design::selector_for;

TEST_CASE("selector_for: the MV goes up (MAX) where a lower limit's CV rises with it or an upper limit's falls",
          "[design]") {
  CHECK(std::string(selector_for(true, +0.092)) == "max");   // the heater on T >= 0: more heat
  CHECK(std::string(selector_for(true, -0.119)) == "min");   // the fan on T >= 5: less fan
  CHECK(std::string(selector_for(false, -9.66)) == "max");   // the fan on C <= 1000: more fan
  CHECK(std::string(selector_for(false, +0.092)) == "min");  // a heater on T <= 20: less heat
}

TEST_CASE("round_to gives the paper's printed digits from SIMC's numbers", "[design]") {
  CHECK(round_to(-0.172593, 3, true) == -0.173);
  CHECK(round_to(-14.016, 4, true) == -14.02);
  CHECK(round_to(18.0775, 4, true) == 18.08);
  CHECK(round_to(387.097, 0, false) == 387.0);
  CHECK(round_to(333.564, 0, false) == 334.0);
  CHECK(round_to(333.564, 1, false) == 333.6);
  CHECK(round_to(12345.6, 2, true) == 12000.0);
}
