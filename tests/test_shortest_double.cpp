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
                            1234567890123456.0, 12345678901234567.0, 4503599627370497.0, 9007199254740991.0,
                            9007199254740992.0, 9007199254740994.0, 999999999999999.0, 123456.0, -345598.0, 1e-4, 1e-5, 0.00012345, 0.000099999, 1e-300,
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

namespace {
std::string rounded(double v, int digits) {
  char buf[kShortestDoubleRoom];
  return std::string(buf, write_rounded(v, digits, buf));
}
}  // namespace

TEST_CASE("write_rounded keeps at most N significant digits, halves away from zero, fmt's layout") {
  CHECK(rounded(936.1290322580645, 6) == "936.129");
  CHECK(rounded(3.3756511314, 6) == "3.37565");
  CHECK(rounded(999.9996, 6) == "1000");
  CHECK(rounded(-2.5, 1) == "-3");
  CHECK(rounded(0.000123456789, 3) == "0.000123");
  CHECK(rounded(1.23456789e-5, 4) == "1.235e-05");
  CHECK(rounded(123456789.0, 3) == "123000000");
  CHECK(rounded(2.0, 6) == "2");
  CHECK(rounded(0.0, 6) == "0");
  CHECK(rounded(1e300, 6) == "1e+300");
  CHECK(rounded(0.1, 0) == "0.1");  // 0: not rounded
  CHECK(rounded(std::numeric_limits<double>::infinity(), 6) == "inf");
  // Any value: the text reads back within half a unit of its last digit,
  // and never has more digits than asked.
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exp10(-8, 18), digits(1, 16);
  int bad = 0;
  for (int i = 0; i < 200000 && bad < 20; ++i) {
    const double v = unit(rng) * std::pow(10.0, exp10(rng));
    const int n = digits(rng);
    const std::string text = rounded(v, n);
    const double back = std::stod(text);
    // Significant: from the first non-zero digit to the last (trailing
    // zeros of an integer only place the point).
    std::string mantissa;
    for (char ch : text.substr(0, text.find('e')))
      if (ch >= '0' && ch <= '9') mantissa += ch;
    const auto first = mantissa.find_first_not_of('0'), last = mantissa.find_last_not_of('0');
    const int significant = first == std::string::npos ? 0 : static_cast<int>(last - first + 1);
    // Half a unit of the last digit kept, and at 15-16 digits the few ulps
    // of the decimal text and its reading back.
    const double bound = (0.5 * std::pow(10.0, 1 - n) + 4e-16) * std::abs(v);
    const bool ok = std::abs(back - v) <= bound && significant <= n;
    if (!ok) UNSCOPED_INFO(fmt::format("{} to {} digits: '{}'", v, n, text));
    bad += !ok;
  }
  CHECK(bad == 0);
}
