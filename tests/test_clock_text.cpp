// The wall-clock texts of the progress lines: a run's and a campaign's.
#include <catch2/catch.hpp>

#include <limits>

#include "run/clock_text.hpp"

using arcmas::clock_text;
using arcmas::eta_text;

TEST_CASE("a duration reads M:SS below an hour and H:MM:SS from an hour on") {
  CHECK(clock_text(0) == "0:00");
  CHECK(clock_text(59.4) == "0:59");
  CHECK(clock_text(59.5) == "1:00");
  CHECK(clock_text(245) == "4:05");
  CHECK(clock_text(3599) == "59:59");
  CHECK(clock_text(3600) == "1:00:00");
  CHECK(clock_text(27 * 3600 + 3 * 60 + 9) == "27:03:09");
}

TEST_CASE("the ETA extrapolates the rate so far to the work left") {
  // A quarter done in 10 s: three quarters left, 30 s.
  CHECK(eta_text(10, 0.25) == "ETA 0:30");
  // A hundredth done in a minute: 99 minutes left.
  CHECK(eta_text(60, 0.01) == "ETA 1:39:00");
  CHECK(eta_text(12, 1.0) == "ETA 0:00");
}

TEST_CASE("the ETA is unknown until some of the work is done") {
  CHECK(eta_text(5, 0) == "ETA --:--");
  CHECK(eta_text(5, -0.5) == "ETA --:--");
  CHECK(eta_text(5, std::numeric_limits<double>::quiet_NaN()) == "ETA --:--");
}
