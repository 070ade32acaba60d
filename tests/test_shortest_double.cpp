#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <fmt/format.h>

#include "output/shortest_double.hpp"

using namespace arcmas;

namespace {

std::string ours(double v) {
  char buf[kShortestDoubleRoom];
  return std::string(buf, write_shortest(v, buf));
}

double from_bits(std::uint64_t b) {
  double v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

// Every mismatch is reported with the double's bits; the count must be zero.
int mismatches(double v) {
  const std::string expected = fmt::format("{}", v);
  const std::string got = ours(v);
  if (got == expected) return 0;
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  UNSCOPED_INFO(fmt::format("bits {:#018x}: fmt '{}', ours '{}'", b, expected, got));
  return 1;
}

}  // namespace

TEST_CASE("write_shortest gives fmt's text for the values that need care") {
  const double lim_max = std::numeric_limits<double>::max();
  const double lim_min = std::numeric_limits<double>::min();
  const double denorm = std::numeric_limits<double>::denorm_min();
  const double special[] = {0.0, -0.0, 1.0, -1.0, 0.1, 0.5, 2.0, 10.0, 100.0, 1e15, 1e16, 1e17, 9999999999999998.0,
                            1234567890123456.0, 12345678901234567.0, 1e-4, 1e-5, 0.00012345, 0.000099999, 1e-300,
                            1e300, 1e100, 1e-100, 1e-10, 5e-324, lim_max, -lim_max, lim_min, denorm, 936.1290322580645,
                            std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::quiet_NaN()};
  int bad = 0;
  for (double v : special) bad += mismatches(v);
  CHECK(bad == 0);
  CHECK(ours(0.0) == "0");
  CHECK(ours(-0.0) == "-0");
  CHECK(ours(1e16) == "1e+16");
  CHECK(ours(1e-5) == "1e-05");
  CHECK(ours(0.0001) == "0.0001");
  CHECK(ours(2.5) == "2.5");
  CHECK(ours(1e-300) == "1e-300");
  CHECK(static_cast<int>(ours(-2.2250738585072014e-308).size()) <= kShortestDoubleMax);
}

TEST_CASE("write_shortest gives fmt's text for random doubles of every kind") {
  std::mt19937_64 rng(20261212);
  int bad = 0;
  // Any bit pattern: every exponent, subnormals, NaNs with payloads.
  for (int i = 0; i < 400000 && bad < 20; ++i) bad += mismatches(from_bits(rng()));
  // Values of the size trajectories hold, with few and many digits.
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exp10(-8, 18);
  std::uniform_int_distribution<int> digits(0, 17);
  for (int i = 0; i < 400000 && bad < 20; ++i) {
    const double scale = std::pow(10.0, exp10(rng));
    double v = unit(rng) * scale;
    const int keep = digits(rng);
    if (keep < 17) {
      const double q = std::pow(10.0, keep);
      v = std::round(v * q) / q;
    }
    bad += mismatches(v);
  }
  // Integers, as times and counts are.
  for (std::int64_t k = -100000; k <= 100000 && bad < 20; k += 7) bad += mismatches(static_cast<double>(k) * 2.0);
  CHECK(bad == 0);
}
