/**
 * @file move_limit.hpp
 * @brief Move suppression on one MV: between two arbitrations the value may
 *        change by at most rate × period, from the value set at the earlier
 *        one. The selector chain's `rate_limit` stage and the host's
 *        conditioning of a controller's commands both use this, so the two
 *        limit a move the same way.
 */
#pragma once

#include <stdexcept>

namespace arcmas::sdk {

class MoveLimit {
 public:
  MoveLimit() = default;
  /** @p rate_per_min: the largest change per minute, in the MV's units;
   *  @p period_s: the time between two arbitrations [s]. */
  MoveLimit(double rate_per_min, double period_s) : max_move_(rate_per_min * period_s / 60.0) {
    if (!(rate_per_min > 0) || !(period_s > 0))
      throw std::invalid_argument("a move limit needs a rate and a period above zero");
  }
  /** The largest change per arbitration. */
  double max_move() const { return max_move_; }
  /** Bring @p value within max_move() of @p last; true if that changed it. */
  bool apply(double last, double& value) const {
    if (value < last - max_move_) {
      value = last - max_move_;
      return true;
    }
    if (value > last + max_move_) {
      value = last + max_move_;
      return true;
    }
    return false;
  }

 private:
  double max_move_{0.0};
};

}  // namespace arcmas::sdk
