#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "plant/noise.hpp"

using namespace arcmas;

TEST_CASE("noise is a pure function of seed, signal and time") {
  const auto key = signal_key("C");
  REQUIRE(gaussian(11, key, 2'000'000) == gaussian(11, key, 2'000'000));
  REQUIRE(gaussian(11, key, 2'000'000) != gaussian(12, key, 2'000'000));
  REQUIRE(gaussian(11, key, 2'000'000) != gaussian(11, signal_key("T"), 2'000'000));
  REQUIRE(gaussian(11, key, 2'000'000) != gaussian(11, key, 4'000'000));
}

TEST_CASE("noise draws are standard normal") {
  const auto key = signal_key("T");
  const int n = 200000;
  double sum = 0, sum2 = 0, sum4 = 0;
  int beyond_2sigma = 0;
  for (int i = 0; i < n; ++i) {
    double z = gaussian(11, key, static_cast<SimTime>(i) * 2'000'000);
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
    if (std::fabs(z) > 2) ++beyond_2sigma;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean, kurt = sum4 / n;
  CHECK(std::fabs(mean) < 0.01);
  CHECK(std::fabs(var - 1.0) < 0.01);
  CHECK(std::fabs(kurt - 3.0) < 0.06);
  // P(|z| > 2) = 0.0455 for a normal law.
  CHECK(std::fabs(static_cast<double>(beyond_2sigma) / n - 0.0455) < 0.002);
}

TEST_CASE("the mixer is the SplitMix64 finaliser") {
  // First output of SplitMix64 seeded with 0 (published reference value).
  REQUIRE(mix64(0) == 0xE220A8397B1DCDAFull);
}
