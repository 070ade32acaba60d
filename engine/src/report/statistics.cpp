#include "report/statistics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace arcmas {

double student_t_975(std::size_t df) {
  static constexpr std::array<double, 30> kTable = {
      12.706204736174698, 4.302652729749464, 3.182446305284263, 2.7764451051977934, 2.570581835636314,
      2.4469118511449692, 2.3646242515927844, 2.306004135204166, 2.2621571628540993, 2.2281388519649385,
      2.200985160082949, 2.1788128296672284, 2.1603686564610127, 2.1447866879169273, 2.131449545559323,
      2.1199052992210112, 2.1098155778331806, 2.10092204024096, 2.093024054408263, 2.0859634472658364,
      2.0796138447276626, 2.0738730679040147, 2.0686576104190406, 2.0638985616280205, 2.059538552753294,
      2.055529438642871, 2.0518305164802833, 2.048407141795244, 2.045229642132703, 2.0422724563012373};
  if (df == 0) throw std::invalid_argument("student_t_975: df must be at least 1");
  if (df <= kTable.size()) return kTable[df - 1];
  const double z = 1.959963984540054;  // the normal 0.975 quantile
  const double n = static_cast<double>(df);
  const double z2 = z * z, z3 = z2 * z, z5 = z3 * z2, z7 = z5 * z2, z9 = z7 * z2;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n) +
         (79 * z9 + 776 * z7 + 1482 * z5 - 1920 * z3 - 945 * z) / (92160 * n * n * n * n);
}

SampleStats sample_stats(std::vector<double> v) {
  if (v.empty()) throw std::invalid_argument("sample_stats: no values");
  std::sort(v.begin(), v.end());
  SampleStats s;
  s.n = v.size();
  s.min = v.front();
  s.max = v.back();
  const std::size_t h = s.n / 2;
  s.median = s.n % 2 ? v[h] : (v[h - 1] + v[h]) / 2;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(s.n);
  if (s.n < 2) {
    s.sd = s.ci_low = s.ci_high = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  const double half = student_t_975(s.n - 1) * s.sd / std::sqrt(static_cast<double>(s.n));
  s.ci_low = s.mean - half;
  s.ci_high = s.mean + half;
  return s;
}

}  // namespace arcmas
