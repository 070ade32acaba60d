#include "plant/rk4_integrator.hpp"

#include <cmath>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

Rk4Integrator::Rk4Integrator(const SolverConfig& c, OdeSystem& system, double t0, const double* x0)
    : system_(system), h_max_(c.step_s), t_(t0) {
  if (!(h_max_ > 0)) throw RunError(fmt::format("rk4: the step must be > 0, got {} s", h_max_));
  const std::size_t n = system.size();
  y_.assign(x0, x0 + n);
  k1_.assign(n, 0.0);
  k2_ = k1_;
  k3_ = k1_;
  k4_ = k1_;
  tmp_ = k1_;
}

void Rk4Integrator::reinit(double t, const double* x) {
  t_ = t;
  y_.assign(x, x + y_.size());
}

void Rk4Integrator::step(double h) {
  const std::size_t n = y_.size();
  double* y = y_.data();
  double* tmp = tmp_.data();
  system_.rhs(t_, y, k1_.data());
  for (std::size_t i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k1_[i];
  system_.rhs(t_ + 0.5 * h, tmp, k2_.data());
  for (std::size_t i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k2_[i];
  system_.rhs(t_ + 0.5 * h, tmp, k3_.data());
  for (std::size_t i = 0; i < n; ++i) tmp[i] = y[i] + h * k3_[i];
  system_.rhs(t_ + h, tmp, k4_.data());
  for (std::size_t i = 0; i < n; ++i) y[i] += h / 6.0 * (k1_[i] + 2.0 * (k2_[i] + k3_[i]) + k4_[i]);
  ++steps_;
}

void Rk4Integrator::advance(double t_out, double* x) {
  const double span = t_out - t_;
  if (span > 0) {
    // Equal steps no longer than h_max_; the tolerance keeps a span that is
    // a whole number of steps (up to rounding) from gaining one more.
    const double ratio = span / h_max_;
    const long n = std::max(1L, static_cast<long>(std::ceil(ratio - 1e-9 * std::max(1.0, ratio))));
    const double h = span / static_cast<double>(n);
    const double t_start = t_;
    for (long k = 0; k < n; ++k) {
      step(h);
      t_ = t_start + static_cast<double>(k + 1) * h;
    }
    t_ = t_out;
    for (std::size_t i = 0; i < y_.size(); ++i)
      if (!std::isfinite(y_[i])) throw RunError(fmt::format("rk4: state {} is not finite at t = {} s", i, t_out));
  }
  for (std::size_t i = 0; i < y_.size(); ++i) x[i] = y_[i];
}

}  // namespace arcmas
