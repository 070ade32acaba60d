// How far a run's solver is from a tight-tolerance reference. The run is
// made once as configured (no outputs); then the plant alone is driven
// twice by the MVs that run applied (see sim/plant_replay.hpp), once with
// the run's solver and once with the adaptive ERK at a tight tolerance, and
// their states are compared at every sample from t = 0. Driving both with
// the same inputs measures the integration alone: a closed loop would add
// whatever its agents make of a tiny difference (a rule agent switching a
// sample earlier). A fixed-step method is good enough for a plant when the
// largest deviation is far inside what the user can accept.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "plant/integrator.hpp"

namespace arcmas {

struct SolverCheckRequest {
  std::filesystem::path scenario;
  std::filesystem::path architecture;
  std::vector<std::string> overrides;
  std::optional<std::uint64_t> seed;
  double reference_rtol{1e-11};
  double reference_atol{1e-13};
};

struct StateDeviation {
  std::string name;   // a plant state or an actuator-lag column
  double largest{0};  // max |solver - reference| over the samples
  double at_s{0};     // where it is largest
};

struct SolverCheck {
  SolverConfig solver, reference;
  long samples{0};
  SolverStats solver_stats, reference_stats;  // of the two replays
  std::vector<StateDeviation> states;
};

/** The run, both replays and their comparison; ConfigError on bad input,
 *  RunError if a run fails. */
SolverCheck check_solver(const SolverCheckRequest& request);

}  // namespace arcmas
