/**
 * @file cv_rate.hpp
 * @brief The rate of change of one measured signal: the least-squares slope
 *        over a sliding window of equally spaced samples.
 */
#pragma once

#include <cstddef>
#include <vector>

namespace arcmas::plugins {

class CvRate {
 public:
  /** A window of @p intervals sample intervals of @p dt_s seconds each
   *  (intervals + 1 samples). */
  CvRate(std::size_t intervals, double dt_s);

  /** Add the newest sample. */
  void push(double y);
  /** The slope [unit/s] of the least-squares line through the window's
   *  samples; 0 until the window is full. */
  double rate() const;

 private:
  std::vector<double> ring_;  // the last intervals + 1 samples
  std::size_t next_{0};       // where the next sample goes
  std::size_t count_{0};
  double dt_s_;
};

}  // namespace arcmas::plugins
