// Where each group of values sits in a trajectory row (and in the metrics'
// view of one sample).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace arcmas {

struct ColumnLayout {
  std::vector<std::string> names;  // "t" first
  // states: the true states then the plant's outputs; measured: the same, measured
  std::size_t states{0}, measured{0}, commands{0}, lagged{0}, disturbances{0}, schedules{0};
  std::vector<std::size_t> lagged_inputs;  // inputs that have a lag column
};

}  // namespace arcmas
