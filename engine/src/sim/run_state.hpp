// The time-varying state of one run, shared by the tiers: the plant's state,
// what the agents observe, their held proposals, the MVs and who won them.
// Tiers read and write it; only Simulation advances time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "arcmas/time.hpp"

namespace arcmas {

struct RunState {
  std::vector<double> x;                // plant states, then actuator-lag states
  std::vector<double> signals;          // measured states and outputs, disturbances, schedules
  std::vector<double> outputs;          // the plant's outputs at the last sample, noise-free
  std::vector<double> proposals;        // per agent, held until its next poll
  std::vector<int32_t> modes;           // per agent, -1 when it reports none
  std::vector<std::string> mode_names;  // per agent, "" when it names none
  std::vector<char> polled;             // per agent: polled since the last arbitration
  std::vector<char> proposed;           // per agent: polled at least once
  std::vector<double> mv;               // per MV: the arbiter's last output
  std::vector<int32_t> winners;         // per MV: index into the arbiter's elements, -1 none
  std::vector<int32_t> conditioned;     // per MV: the conditioning stage that changed it, -1 none
  std::vector<int32_t> tied;            // per MV: the bound the winner's request equalled (mv_bounds.hpp)
  std::vector<char> at_bound;           // per MV: the command sits on a bound (its clip's or its range's)
  /** The inputs of the plant changed at the current instant: the
   *  integrator must restart there. */
  bool reinit{false};
  long samples{0};
};

}  // namespace arcmas
