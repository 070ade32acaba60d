#include "design/linear_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <unsupported/Eigen/MatrixFunctions>

namespace arcmas::design {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

Index idx(std::size_t i) { return static_cast<Index>(i); }

// Relative step of the central differences: near the cube root of the
// double precision, where truncation and rounding errors balance.
constexpr double kRelativeStep = 1e-5;

// The step response is followed on a grid of this many steps per slowest
// time constant, for at most this many of them.
constexpr double kStepsPerTau = 200.0;
constexpr double kHorizonTaus = 60.0;

void sort_complex(std::vector<std::complex<double>>& v) {
  std::sort(v.begin(), v.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
}

// d f / d (x, u) of the plant alone, n x (n + m), at the point.
MatrixXd plant_jacobian(const OperatingPoint& p, bool finite_differences) {
  const std::size_t n = p.states().size(), m = p.inputs().size();
  std::vector<double> x(n), u(m), d(p.disturbances().size());
  for (std::size_t i = 0; i < n; ++i) x[i] = p.states()[i].value;
  for (std::size_t i = 0; i < m; ++i) u[i] = p.inputs()[i].value;
  for (std::size_t j = 0; j < d.size(); ++j) d[j] = p.disturbances()[j].value;
  MatrixXd J(idx(n), idx(n + m));
  if (!finite_differences) {
    std::vector<double> jac(n * (n + m), 0.0);
    p.plant().jacobian(0.0, x.data(), u.data(), d.data(), jac.data());
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t c = 0; c < n + m; ++c) J(idx(r), idx(c)) = jac[r * (n + m) + c];
    return J;
  }
  std::vector<double> fp(n), fm(n);
  for (std::size_t c = 0; c < n + m; ++c) {
    const bool is_state = c < n;
    double& v = is_state ? x[c] : u[c - n];
    double scale = 1.0;
    if (is_state) {
      scale = p.state_descriptions()[c].scale;
    } else {
      const InputInfo& in = p.input_infos()[c - n];
      scale = in.max > in.min ? in.max - in.min : 1.0;
    }
    const double h = kRelativeStep * std::max(scale, std::fabs(v));
    const double v0 = v;
    v = v0 + h;
    p.plant().derivatives(0.0, x.data(), u.data(), d.data(), fp.data());
    v = v0 - h;
    p.plant().derivatives(0.0, x.data(), u.data(), d.data(), fm.data());
    v = v0;
    for (std::size_t r = 0; r < n; ++r) J(idx(r), idx(c)) = (fp[r] - fm[r]) / (2.0 * h);
  }
  return J;
}

}  // namespace

const char* to_string(JacobianSource source) {
  return source == JacobianSource::analytic ? "the plant's analytic Jacobian" : "central finite differences";
}

bool right_half_plane(std::complex<double> z, double scale) { return z.real() > 1e-9 * scale; }

LinearModel linearise(const OperatingPoint& p, const LinearisationOptions& o) {
  const std::size_t n = p.states().size(), m = p.inputs().size();
  LinearModel lm;
  lm.jacobian = o.finite_differences || !p.plant().has_jacobian() ? JacobianSource::finite_differences
                                                                  : JacobianSource::analytic;
  const MatrixXd J = plant_jacobian(p, lm.jacobian == JacobianSource::finite_differences);

  // Lag states after the plant's, in the inputs' order.
  std::vector<int> lag_state(m, -1);
  std::size_t N = n;
  for (std::size_t i = 0; i < m; ++i)
    if (o.lags && p.lags_s()[i] > 0) lag_state[i] = static_cast<int>(N++);
  lm.with_lags = N > n;
  for (const auto& s : p.states()) {
    lm.states.push_back(s.name);
    lm.state_units.push_back(s.unit);
  }
  for (std::size_t i = 0; i < m; ++i)
    if (lag_state[i] >= 0) {
      lm.states.push_back(p.inputs()[i].name + "_act");
      lm.state_units.push_back(p.inputs()[i].unit);
    }
  for (const auto& in : p.inputs()) {
    lm.inputs.push_back(in.name);
    lm.input_units.push_back(in.unit);
  }

  lm.A = MatrixXd::Zero(idx(N), idx(N));
  lm.B = MatrixXd::Zero(idx(N), idx(m));
  lm.A.topLeftCorner(idx(n), idx(n)) = J.leftCols(idx(n));
  for (std::size_t i = 0; i < m; ++i) {
    if (lag_state[i] < 0) {
      lm.B.col(idx(i)).head(idx(n)) = J.col(idx(n + i));
      continue;
    }
    const Index s = lag_state[i];
    const double rate = 1.0 / p.lags_s()[i];
    lm.A.col(s).head(idx(n)) = J.col(idx(n + i));
    lm.A(s, s) = -rate;
    lm.B(s, idx(i)) = rate;
  }

  std::vector<std::string> outputs = o.outputs;
  if (outputs.empty())
    for (const auto& s : p.states()) outputs.push_back(s.name);
  lm.C = MatrixXd::Zero(idx(outputs.size()), idx(N));
  lm.D = MatrixXd::Zero(idx(outputs.size()), idx(m));
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const auto it = std::find_if(p.states().begin(), p.states().end(),
                                 [&](const PointValue& s) { return s.name == outputs[k]; });
    if (it == p.states().end()) {
      std::vector<std::string> names;
      for (const auto& s : p.states()) names.push_back(s.name);
      throw std::invalid_argument(fmt::format("unknown CV '{}'; the CVs are states of plant '{}': {}", outputs[k],
                                              p.plugin(), fmt::join(names, ", ")));
    }
    const std::size_t i = static_cast<std::size_t>(it - p.states().begin());
    lm.C(idx(k), idx(i)) = 1.0;
    lm.outputs.push_back(it->name);
    lm.output_units.push_back(it->unit);
  }
  if (!lm.A.allFinite() || !lm.B.allFinite())
    throw LinearModelError(fmt::format("the Jacobian of plant '{}' ({}) is not finite at this point", p.plugin(),
                                       to_string(lm.jacobian)));
  return lm;
}

std::size_t LinearModel::input_index(const std::string& name) const {
  return static_cast<std::size_t>(std::find(inputs.begin(), inputs.end(), name) - inputs.begin());
}

std::size_t LinearModel::output_index(const std::string& name) const {
  return static_cast<std::size_t>(std::find(outputs.begin(), outputs.end(), name) - outputs.begin());
}

MatrixXd LinearModel::steady_state_gain() const {
  const Eigen::FullPivLU<MatrixXd> lu(A);
  if (!lu.isInvertible())
    throw LinearModelError(fmt::format(
        "A is singular (rank {} of {}): the plant integrates at this point and has no steady-state gain",
        lu.rank(), A.rows()));
  return D - C * lu.solve(B);
}

std::vector<std::complex<double>> LinearModel::poles() const {
  std::vector<std::complex<double>> out;
  if (A.rows() == 0) return out;
  const Eigen::EigenSolver<MatrixXd> es(A, false);
  for (Index i = 0; i < es.eigenvalues().size(); ++i) out.push_back(es.eigenvalues()(i));
  sort_complex(out);
  return out;
}

std::vector<std::complex<double>> LinearModel::transmission_zeros() const {
  if (C.rows() != B.cols())
    throw std::invalid_argument(fmt::format(
        "transmission zeros are computed for a square system; this one has {} outputs and {} inputs", C.rows(),
        B.cols()));
  const Index n = A.rows(), m = B.cols();
  MatrixXd M(n + m, n + m), N = MatrixXd::Zero(n + m, n + m);
  M << A, B, C, D;
  N.topLeftCorner(n, n).setIdentity();
  const Eigen::GeneralizedEigenSolver<MatrixXd> ges(M, N, false);
  // The pencil has n + m generalised eigenvalues; those of the singular
  // part of N are infinite and come out with a beta at rounding level.
  const double scale = std::max({M.cwiseAbs().maxCoeff(), 1.0});
  std::vector<std::complex<double>> out;
  for (Index i = 0; i < n + m; ++i) {
    const std::complex<double> alpha = ges.alphas()(i);
    const double beta = ges.betas()(i);
    if (std::fabs(beta) <= 1e-10 * std::max(scale, std::abs(alpha))) continue;
    out.push_back(alpha / beta);
  }
  sort_complex(out);
  return out;
}

VectorXd LinearModel::step_response(std::size_t input, double t) const {
  // x(t) = integral_0^t e^{A s} ds b = A^-1 (e^{A t} - I) b.
  const MatrixXd E = (A * t).exp();
  const VectorXd x = A.fullPivLu().solve((E - MatrixXd::Identity(A.rows(), A.cols())) * B.col(idx(input)));
  return C * x + D.col(idx(input));
}

StepFeatures LinearModel::step_features(std::size_t input, std::size_t output) const {
  StepFeatures f;
  const std::string& mv = inputs.at(input);
  const std::string& cv = outputs.at(output);
  double slowest = std::numeric_limits<double>::infinity();
  for (const auto& p : poles()) {
    if (!(p.real() < 0))
      throw LinearModelError(fmt::format("the step response of {} to {} does not settle: the linear model has a pole "
                                         "at {:.6g}{:+.6g}i 1/s, not in the left half-plane",
                                         cv, mv, p.real(), p.imag()));
    slowest = std::min(slowest, -p.real());
  }
  f.gain = steady_state_gain()(idx(output), idx(input));
  // A gain this small against the largest the input has on any state is no gain.
  const MatrixXd G = steady_state_gain();
  const double step_scale = std::max(G.col(idx(input)).cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  if (!(std::fabs(f.gain) > 1e-12 * step_scale) || !std::isfinite(f.gain))
    throw LinearModelError(
        fmt::format("G(0) of the pair is zero ({:.3g}): {} does not move {} at steady state here", f.gain, mv, cv));

  // March on an exact discretisation, then narrow the crossing by bisection.
  const double h = 1.0 / (slowest * kStepsPerTau);
  const auto steps = static_cast<long>(kHorizonTaus * kStepsPerTau);
  const MatrixXd Phi = (A * h).exp();
  const Eigen::FullPivLU<MatrixXd> lu(A);
  const VectorXd gamma = lu.solve((Phi - MatrixXd::Identity(A.rows(), A.cols())) * B.col(idx(input)));
  const double sign = f.gain > 0 ? 1.0 : -1.0;
  const double target = (1.0 - std::exp(-1.0)) * std::fabs(f.gain);  // in the direction of the final change
  const double target28 = (1.0 - std::exp(-1.0 / 3.0)) * std::fabs(f.gain);  // 28.3 %: the two-point fit's other point
  VectorXd x = VectorXd::Zero(A.rows());
  auto y_of = [&](const VectorXd& state) { return sign * (C.row(idx(output)).dot(state) + D(idx(output), idx(input))); };
  double lowest = 0.0, highest = 0.0, y = y_of(x);
  long crossed = -1, crossed28 = -1;
  for (long k = 1; k <= steps; ++k) {
    x = Phi * x + gamma;
    y = y_of(x);
    if (crossed < 0) lowest = std::min(lowest, y);
    highest = std::max(highest, y);
    if (crossed28 < 0 && y >= target28) crossed28 = k;
    if (crossed < 0 && y >= target) crossed = k;
  }
  if (crossed < 0 || std::fabs(y - std::fabs(f.gain)) > 1e-6 * std::fabs(f.gain))
    throw LinearModelError(fmt::format("the step response of {} to {} does not settle within {:g} times the "
                                       "slowest time constant ({:.6g} s)",
                                       cv, mv, kHorizonTaus, 1.0 / slowest));
  // Each first crossing, narrowed by bisection within its step.
  auto first_crossing = [&](long k, double level) {
    double lo = static_cast<double>(k - 1) * h, hi = static_cast<double>(k) * h;
    for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (sign * step_response(input, mid)(idx(output)) >= level)
        hi = mid;
      else
        lo = mid;
    }
    return 0.5 * (lo + hi);
  };
  f.t63_s = first_crossing(crossed, target);
  f.t28_s = first_crossing(crossed28, target28);
  f.inverse_response = lowest < -1e-6 * std::fabs(f.gain);
  f.overshoot = std::max(0.0, highest / std::fabs(f.gain) - 1.0);
  if (f.overshoot < 1e-9) f.overshoot = 0.0;
  return f;
}

}  // namespace arcmas::design
