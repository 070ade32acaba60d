// A plant linearised at an operating point, as a state-space model
//   dx/dt = A x + B u,   y = C x + D u
// in deviations from the point, in each signal's own unit (no scaling).
// x is the plant's states, followed (with lags) by one state per lagged MV
// (named "<mv>_act", as in the trajectory); u is the commands entering the
// actuators; y is the CVs, each a plant state, so D is zero. The plant's
// derivatives come from its analytic Jacobian where it has one, from
// central finite differences otherwise (or when asked); the lag rows are
// exact either way.
#pragma once

#include <complex>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "design/operating_point.hpp"

namespace arcmas::design {

enum class JacobianSource { analytic, finite_differences };
const char* to_string(JacobianSource source);

struct LinearisationOptions {
  bool lags{true};                   ///< the scenario's actuator lags as states of the model
  std::vector<std::string> outputs;  ///< the CVs, plant states by name; empty: every plant state
  bool finite_differences{false};    ///< central differences even where the plant has a Jacobian
};

/** Something the model cannot give at this point (a singular A, an
 *  unstable pair's step response): the message says what and why. */
class LinearModelError : public std::domain_error {
 public:
  using std::domain_error::domain_error;
};

/** The features of one output's response to a unit step in one input. */
struct StepFeatures {
  double gain{0.0};          ///< its final change, G(0) [output unit / input unit]
  double t63_s{0.0};         ///< when it first reaches 1 - 1/e of that change [s]
  double t28_s{0.0};         ///< when it first reaches 1 - e^(-1/3) (28.3 %) of it [s]
  bool inverse_response{false};  ///< it first moves the other way (a right-half-plane zero)
  double overshoot{0.0};     ///< its largest excursion past the final change, as a share of it
};

struct LinearModel {
  Eigen::MatrixXd A, B, C, D;
  std::vector<std::string> states, inputs, outputs;
  std::vector<std::string> state_units, input_units, output_units;
  JacobianSource jacobian{JacobianSource::analytic};
  bool with_lags{false};  ///< some lag state is in x

  /** The position of input (output) @p name, or inputs.size()
   *  (outputs.size()) when the model has none of that name. */
  std::size_t input_index(const std::string& name) const;
  std::size_t output_index(const std::string& name) const;

  /** G(0) = D - C A^-1 B, output unit per input unit. LinearModelError
   *  when A is singular (an integrator: no steady-state gain). */
  Eigen::MatrixXd steady_state_gain() const;
  /** The eigenvalues of A, sorted by real part, then imaginary part. */
  std::vector<std::complex<double>> poles() const;
  /** The finite generalised eigenvalues of the Rosenbrock system matrix
   *  pencil ([A B; C D], [I 0; 0 0]), sorted as the poles; for a square
   *  system only (std::invalid_argument otherwise). */
  std::vector<std::complex<double>> transmission_zeros() const;
  /** y(t) for a unit step in @p input at t = 0 from the point (deviations). */
  Eigen::VectorXd step_response(std::size_t input, double t_s) const;
  /** The step response of @p output to @p input, reduced to its features.
   *  LinearModelError where it does not settle (a pole with real part >= 0)
   *  or does not move (G(0) element zero). */
  StepFeatures step_features(std::size_t input, std::size_t output) const;
};

/** The model of @p point's plant. std::invalid_argument on an output that
 *  is no plant state (the message lists them). */
LinearModel linearise(const OperatingPoint& point, const LinearisationOptions& options);

/** Is @p z in the open right half-plane beyond rounding: Re z above 1e-9
 *  of @p scale (the size of the model's rates, e.g. the largest |pole|)? */
bool right_half_plane(std::complex<double> z, double scale);

}  // namespace arcmas::design
