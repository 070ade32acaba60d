// collect's statistics: Student t quantiles against published values, and
// a sample's summary checked by hand.
#include <catch2/catch.hpp>

#include <cmath>

#include "report/statistics.hpp"

using namespace arcmas;

TEST_CASE("statistics: the 0.975 quantile of Student's t, against known values") {
  // Values from standard tables (to the digits printed there) and, past 30,
  // from the t distribution's inverse CDF evaluated to 12 digits.
  CHECK(student_t_975(1) == Approx(12.7062047362).epsilon(1e-10));
  CHECK(student_t_975(2) == Approx(4.30265272975).epsilon(1e-10));
  CHECK(student_t_975(5) == Approx(2.57058183564).epsilon(1e-10));
  CHECK(student_t_975(10) == Approx(2.22813885196).epsilon(1e-10));
  CHECK(student_t_975(15) == Approx(2.13144954556).epsilon(1e-10));
  CHECK(student_t_975(30) == Approx(2.04227245630).epsilon(1e-10));
  CHECK(student_t_975(31) == Approx(2.03951344640).epsilon(5e-8));
  CHECK(student_t_975(40) == Approx(2.02107539031).epsilon(1e-8));
  CHECK(student_t_975(100) == Approx(1.98397151852).epsilon(1e-9));
  CHECK(student_t_975(1000) == Approx(1.96233908083).epsilon(1e-10));
  // Decreasing towards the normal quantile.
  for (std::size_t df = 1; df < 200; ++df) CHECK(student_t_975(df + 1) < student_t_975(df));
  CHECK(student_t_975(1000000) == Approx(1.959963984540054).epsilon(2e-6));
  CHECK_THROWS(student_t_975(0));
}

TEST_CASE("statistics: mean, sd, median and the t interval of a small sample, by hand") {
  // 2, 4, 4, 5, 10: mean 5, squares of deviations 9+1+1+0+25 = 36, sd = sqrt(36/4) = 3,
  // half-width t(0.975, 4) * 3 / sqrt(5) = 2.7764451052 * 1.3416407865 = 3.7249...
  const SampleStats s = sample_stats({10, 4, 2, 5, 4});
  CHECK(s.n == 5);
  CHECK(s.mean == 5.0);
  CHECK(s.sd == 3.0);
  CHECK(s.min == 2.0);
  CHECK(s.median == 4.0);
  CHECK(s.max == 10.0);
  CHECK(s.ci_low == Approx(5 - 2.7764451051977934 * 3 / std::sqrt(5.0)));
  CHECK(s.ci_high == Approx(8.72491).epsilon(1e-5));
  const SampleStats even = sample_stats({1, 3, 2, 8});
  CHECK(even.median == 2.5);
  const SampleStats one = sample_stats({7});
  CHECK(one.mean == 7);
  CHECK(std::isnan(one.sd));
  CHECK(std::isnan(one.ci_low));
  CHECK_THROWS(sample_stats({}));
}
