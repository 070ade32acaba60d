// Summary statistics of a sample, for `arcmas collect`: n, mean, standard
// deviation (n - 1 in the denominator), min, median, max and the 95 %
// confidence interval of the mean from Student's t.
#pragma once

#include <cstddef>
#include <vector>

namespace arcmas {

/** The 0.975 quantile of Student's t with @p df degrees of freedom (df >= 1):
 *  tabulated to 1e-12 for df <= 30, beyond that the Cornish-Fisher expansion
 *  about the normal quantile, to terms in 1/df^4 (error below 5e-8, at df = 31). */
double student_t_975(std::size_t df);

struct SampleStats {
  std::size_t n{0};
  double mean{0};
  double sd{0};  // NaN when n < 2
  double min{0};
  double median{0};
  double max{0};
  double ci_low{0};  // mean -/+ t(0.975, n-1) sd / sqrt(n); NaN when n < 2
  double ci_high{0};
};

/** The statistics of a non-empty sample. */
SampleStats sample_stats(std::vector<double> values);

}  // namespace arcmas
