// A first-order-plus-dead-time model fitted to a step response.
//
// The response of y to a step du in the MV at t = 0, from a steady y0:
//   y(t) = y0                                         t <= theta
//   y(t) = y0 + Kp du (1 - exp(-(t - theta) / tau))   t >  theta
// The fit, in two stages:
//   1. Kp from the final value, (y_end - y0) / du, and a two-point start
//      (Smith's method): with t28 and t63 the first times the response has
//      made 28.3 % and 63.2 % of its change, tau = 1.5 (t63 - t28) and
//      theta = max(0, t63 - tau).
//   2. Least squares on Kp, tau and theta: the sum of squared differences
//      between the samples and the model is minimised by a Nelder-Mead
//      simplex started at the stage-1 figures (so a window that ends a
//      little short of the final value does not bias Kp).
// The residual reported is the root mean square of those differences,
// divided by |Kp du| so that fits of different loops compare.
// A response has settled when its last tenth changed by less than
// `settle_tolerance` (default 1 %) of its total change; a response that has
// not, or that barely moved, has no trustworthy model: fit() says why
// instead of returning one.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "design/simc.hpp"

namespace arcmas::design {

/** A step response sampled at increasing times t >= 0 (the step at t = 0). */
struct StepResponse {
  std::vector<double> t;  ///< [s], increasing, t[0] = 0
  std::vector<double> y;  ///< the CV, same length
  double y0{0.0};         ///< the steady value before the step
  double du{0.0};         ///< the MV step, nonzero
};

struct FopdtFit {
  Fopdt model;
  Fopdt two_point;            ///< the stage-1 figures the least squares started from
  double residual{0.0};       ///< RMS of the misfit / |Kp du|
  double settled_change{0.0}; ///< change over the last tenth / total change
};

struct FitOptions {
  double settle_tolerance{0.01};
  double min_change{1e-9};  ///< |y_end - y0| below this: the MV does not move the CV
};

/** The fit, or std::invalid_argument naming the reason there is none (too
 *  few samples, times not increasing, du = 0, no change, not settled). */
FopdtFit fit_fopdt(const StepResponse& r, const FitOptions& options = {});

/** The model's response at @p t (the formula above). */
double fopdt_response(const Fopdt& m, double y0, double du, double t);

}  // namespace arcmas::design
