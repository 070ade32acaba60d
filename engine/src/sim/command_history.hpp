// The MVs of every arbitration of a run, kept for replaying the plant alone
// (benchmarks). Stored flat and reserved for the whole run before it
// starts, so keeping it allocates nothing per arbitration.
#pragma once

#include <cstddef>
#include <vector>

#include "arcmas/time.hpp"

namespace arcmas {

class CommandHistory {
 public:
  /** Room for @p entries arbitrations of @p width MVs each; clears it. */
  void reserve(std::size_t width, std::size_t entries) {
    width_ = width;
    times_.clear();
    values_.clear();
    times_.reserve(entries);
    values_.reserve(entries * width);
  }
  void add(SimTime t, const double* mv) {
    times_.push_back(t);
    values_.insert(values_.end(), mv, mv + width_);
  }
  std::size_t size() const { return times_.size(); }
  std::size_t width() const { return width_; }
  SimTime time(std::size_t k) const { return times_[k]; }
  /** The width() MVs of entry @p k. */
  const double* values(std::size_t k) const { return values_.data() + k * width_; }

 private:
  std::size_t width_{0};
  std::vector<SimTime> times_;
  std::vector<double> values_;
};

}  // namespace arcmas
