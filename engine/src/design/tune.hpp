// `arcmas design tune`: simulated step tests on chosen (MV, CV) pairs of a
// scenario's plant at an operating point, a first-order-plus-dead-time model
// fitted to each (design/fopdt_fit.hpp), and SIMC settings from it.
//
// Per pair, two symmetric steps, +delta and -delta from the point's MV
// value, each from the same steady state (only the one that stays inside
// the MV's range where the point sits within delta of a bound, as
// an MV at the bottom of its range does; the output says so):
//   convention  the steps on the plant WITHOUT its actuator lags; Kp, tau
//               the mean of the two fits; theta = the MV's actuator lag
//               (the paper's effective-delay convention). These settings
//               are the ones reported as the tuning.
//   lagged      the same steps with the lags inside (only for an MV that
//               has one); Kp, tau and theta all fitted, for comparison: the
//               difference of each figure from the convention's is given.
// The window of a step starts at 10 min and doubles until the response has
// settled (fopdt_fit's criterion), up to --max-window (default 48 h); a pair
// that never settles is an error, as is one whose MV does not move its CV.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "design/fopdt_fit.hpp"
#include "design/operating_point.hpp"
#include "design/plant_analysis.hpp"
#include "design/simc.hpp"

namespace arcmas::design {

struct TuneRequest {
  std::filesystem::path scenario;
  std::vector<HeldValue> at;
  std::vector<PairRequest> pairs;  ///< at least one
  std::optional<double> delta;     ///< the step [MV unit]; default 1 % of the MV's range (small: the fit is linear)
  TauCRule rule;
  double max_window_s{48 * 3600.0};
};

/** The symmetric steps of one setting and the model they give; one of the
 *  two is left out where the point sits within delta of a range bound. */
struct StepPair {
  std::optional<FopdtFit> up, down;
  Fopdt model;  ///< the mean of the two fits (theta: see the file's comment)
  PiSettings pi;
};

struct PairTune {
  std::string mv, cv, mv_unit, cv_unit;
  double u0{0.0}, delta{0.0}, lag_s{0.0};
  StepPair convention;
  std::optional<StepPair> lagged;  ///< only for an MV with a lag
};

struct TuneResult {
  TuneRequest request;
  OperatingPoint point;
  std::vector<PairTune> pairs;

  nlohmann::json to_json() const;
  std::string to_markdown() const;
};

/** The step tests and fits; ConfigError on bad input and on a pair that
 *  gives no model (never settles, does not move, leaves the MV's range). */
TuneResult tune_pairs(const TuneRequest& request);

}  // namespace arcmas::design
