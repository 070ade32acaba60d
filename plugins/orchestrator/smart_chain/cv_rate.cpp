#include "cv_rate.hpp"

namespace arcmas::plugins {

CvRate::CvRate(std::size_t intervals, double dt_s) : ring_(intervals + 1, 0.0), dt_s_(dt_s) {}

void CvRate::push(double y) {
  ring_[next_] = y;
  next_ = (next_ + 1) % ring_.size();
  if (count_ < ring_.size()) ++count_;
}

double CvRate::rate() const {
  const std::size_t n = ring_.size();
  if (count_ < n) return 0.0;
  // Samples oldest first at x = 0, 1, ..., n - 1 (in intervals).
  const double x_mean = static_cast<double>(n - 1) / 2.0;
  double y_mean = 0.0;
  for (double y : ring_) y_mean += y;
  y_mean /= static_cast<double>(n);
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = static_cast<double>(i) - x_mean;
    sxy += dx * (ring_[(next_ + i) % n] - y_mean);
    sxx += dx * dx;
  }
  return sxy / sxx / dt_s_;
}

}  // namespace arcmas::plugins
