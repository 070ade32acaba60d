#include "design/fopdt_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace arcmas::design {

namespace {

// The first time the response has made @p fraction of its change, linearly
// interpolated between samples; NaN if it never does.
double time_to_fraction(const StepResponse& r, double change, double fraction) {
  const double target = fraction * change;
  for (std::size_t k = 1; k < r.t.size(); ++k) {
    const double a = r.y[k - 1] - r.y0, b = r.y[k] - r.y0;
    if ((change > 0 ? b >= target : b <= target)) {
      if (b == a) return r.t[k];
      return r.t[k - 1] + (target - a) / (b - a) * (r.t[k] - r.t[k - 1]);
    }
  }
  return std::nan("");
}

double sse(const StepResponse& r, double Kp, double tau, double theta) {
  if (!(tau > 0) || theta < 0) return INFINITY;
  const Fopdt m{Kp, tau, theta};
  double s = 0;
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    const double e = r.y[k] - fopdt_response(m, r.y0, r.du, r.t[k]);
    s += e * e;
  }
  return s;
}

// Nelder-Mead on (Kp, tau, theta), standard coefficients (reflection 1,
// expansion 2, contraction and shrink 1/2), each axis scaled by its start.
using Point = std::array<double, 3>;

Point minimise(const StepResponse& r, const Point& start) {
  const auto f = [&](const Point& p) { return sse(r, p[0], p[1], p[2]); };
  constexpr int n = 3;
  std::array<Point, n + 1> x;
  x.fill(start);
  const std::array<double, n> step = {0.05 * start[0], 0.1 * start[1], std::max(0.1 * start[2], 0.02 * start[1])};
  for (int i = 0; i < n; ++i) x[i + 1][i] += step[i];
  std::array<double, n + 1> fx;
  for (int i = 0; i <= n; ++i) fx[i] = f(x[i]);
  for (int it = 0; it < 5000; ++it) {
    std::array<int, n + 1> order;
    for (int i = 0; i <= n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) { return fx[a] < fx[b]; });
    const int best = order[0], worst = order[n];
    if (std::fabs(fx[worst] - fx[best]) <= 1e-16 * (1e-30 + fx[best]) + 1e-300) break;
    Point c{};
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < n; ++d) c[d] += x[order[i]][d] / n;
    const auto along = [&](double k) {
      Point p;
      for (int d = 0; d < n; ++d) p[d] = c[d] + k * (x[worst][d] - c[d]);
      return p;
    };
    const Point xr = along(-1.0);
    const double fr = f(xr);
    if (fr < fx[best]) {
      const Point xe = along(-2.0);
      const double fe = f(xe);
      if (fe < fr) {
        x[worst] = xe, fx[worst] = fe;
      } else {
        x[worst] = xr, fx[worst] = fr;
      }
    } else if (fr < fx[order[n - 1]]) {
      x[worst] = xr, fx[worst] = fr;
    } else {
      const Point xc = fr < fx[worst] ? along(-0.5) : along(0.5);
      const double fc = f(xc);
      if (fc < std::min(fr, fx[worst])) {
        x[worst] = xc, fx[worst] = fc;
      } else {
        for (int i = 1; i <= n; ++i) {
          for (int d = 0; d < n; ++d) x[order[i]][d] = (x[order[i]][d] + x[best][d]) / 2;
          fx[order[i]] = f(x[order[i]]);
        }
      }
    }
  }
  return x[std::min_element(fx.begin(), fx.end()) - fx.begin()];
}

}  // namespace

double fopdt_response(const Fopdt& m, double y0, double du, double t) {
  if (t <= m.theta) return y0;
  return y0 + m.Kp * du * (1.0 - std::exp(-(t - m.theta) / m.tau));
}

FopdtFit fit_fopdt(const StepResponse& r, const FitOptions& o) {
  if (r.t.size() != r.y.size()) throw std::invalid_argument("step response: times and values differ in number");
  if (r.t.size() < 10) throw std::invalid_argument("step response: fewer than 10 samples");
  for (std::size_t k = 1; k < r.t.size(); ++k)
    if (!(r.t[k] > r.t[k - 1])) throw std::invalid_argument("step response: times must increase");
  for (double v : r.y)
    if (!std::isfinite(v)) throw std::invalid_argument("step response: a value is not finite");
  if (!(r.du != 0.0) || !std::isfinite(r.du)) throw std::invalid_argument("step response: the MV step is zero");
  const double change = r.y.back() - r.y0;
  if (!(std::fabs(change) > o.min_change))
    throw std::invalid_argument(fmt::format("the CV moved by {:g} for an MV step of {:g}: the MV does not move it", change, r.du));

  // The last tenth of the window.
  const double t_end = r.t.back();
  std::size_t k_tail = r.t.size() - 1;
  while (k_tail > 0 && r.t[k_tail] > 0.9 * t_end) --k_tail;
  FopdtFit out;
  out.settled_change = std::fabs(r.y.back() - r.y[k_tail]) / std::fabs(change);
  if (out.settled_change > o.settle_tolerance)
    throw std::invalid_argument(fmt::format(
        "the step response has not settled: its last tenth ({:g} s) still moved {:.2g} % of its change; "
        "make the step test longer",
        t_end - r.t[k_tail], 100.0 * out.settled_change));

  const double Kp = change / r.du;
  const double t28 = time_to_fraction(r, change, 0.283), t63 = time_to_fraction(r, change, 0.632);
  if (!std::isfinite(t28) || !std::isfinite(t63) || !(t63 > t28))
    throw std::invalid_argument("step response: no 28 % and 63 % points (is it monotonic?)");
  const double tau0 = 1.5 * (t63 - t28);
  out.two_point = Fopdt{Kp, tau0, std::max(0.0, t63 - tau0)};
  const Point best = minimise(r, {Kp, out.two_point.tau, out.two_point.theta});
  out.model = Fopdt{best[0], best[1], std::max(0.0, best[2])};
  out.residual = std::sqrt(sse(r, out.model.Kp, out.model.tau, out.model.theta) / static_cast<double>(r.t.size())) /
                 std::fabs(change);
  return out;
}

}  // namespace arcmas::design
