#include "quadtank.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "quadtank_schema.hpp"

namespace arcmas::plugins {

namespace {

/** The paper's two operating points (its Table 2): pump gains, valve
 *  splits and the pump voltages it runs them at. */
struct OperatingPoint {
  const char* name;
  double k1, k2, gamma1, gamma2, v0;
};
constexpr OperatingPoint kMinimumPhase{"minimum_phase", 3.33, 3.35, 0.70, 0.60, 3.00};
constexpr OperatingPoint kNonminimumPhase{"nonminimum_phase", 3.14, 3.29, 0.43, 0.34, 3.15};

const char* const kLevels[] = {"h1", "h2", "h3", "h4"};
const char* const kInflows[] = {"q_d1", "q_d2", "q_d3", "q_d4"};

}  // namespace

QuadTank::QuadTank(const sdk::Params& given, const sdk::Context&, sdk::Host&) {
  static const nlohmann::json schema = nlohmann::json::parse(quadtank_param_schema);
  const sdk::Params p = given.with_defaults(schema);
  const std::string point = p.string("operating_point");
  const OperatingPoint& op = point == kNonminimumPhase.name ? kNonminimumPhase : kMinimumPhase;
  if (point != kMinimumPhase.name && point != kNonminimumPhase.name)
    throw sdk::ParamError(p.path("operating_point"),
                          "must be minimum_phase or nonminimum_phase, got '" + point + "'");
  for (int i = 0; i < 4; ++i) {
    const std::string n = std::to_string(i + 1);
    c_.A[i] = p.positive("A" + n);
    c_.a[i] = p.positive("a" + n);
  }
  c_.k = {p.positive("k1", op.k1), p.positive("k2", op.k2)};
  c_.gamma = {p.number("gamma1", op.gamma1), p.number("gamma2", op.gamma2)};
  for (int j = 0; j < 2; ++j)
    if (!(c_.gamma[j] >= 0.0 && c_.gamma[j] <= 1.0))
      throw sdk::ParamError(p.path("gamma" + std::to_string(j + 1)), "must be within 0..1");
  v_guess_ = op.v0;
  c_.g = p.positive("g");
  c_.h_max = p.positive("h_max");
  c_.v_max = p.positive("v_max");
}

std::array<double, 4> QuadTank::steady_state(double v1, double v2) const {
  // q_out,i = a_i sqrt(2 g h_i) equals the tank's inflow q_in,i, so
  // h_i = (q_in,i / a_i)^2 / (2 g); an upper tank's outflow is its inflow.
  const double q1 = c_.k[0] * v1, q2 = c_.k[1] * v2;
  const double in3 = (1.0 - c_.gamma[1]) * q2, in4 = (1.0 - c_.gamma[0]) * q1;
  const double in1 = c_.gamma[0] * q1 + in3, in2 = c_.gamma[1] * q2 + in4;
  const std::array<double, 4> in{in1, in2, in3, in4};
  std::array<double, 4> h{};
  for (int i = 0; i < 4; ++i) h[i] = (in[i] / c_.a[i]) * (in[i] / c_.a[i]) / (2.0 * c_.g);
  return h;
}

nlohmann::json QuadTank::describe() const {
  // The steady-state solve starts from the closed form at the paper's pump
  // voltages for the operating point chosen.
  const auto guess = steady_state(v_guess_, v_guess_);
  // Those voltages are also the pumps' nominal commands: where a scenario
  // that gives no initial value starts them (within v_max).
  const double v_nominal = std::min(v_guess_, c_.v_max);
  nlohmann::json states = nlohmann::json::array(), inflows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    states.push_back({{"name", kLevels[i]}, {"unit", "cm"}, {"guess", guess[i]}, {"scale", 10.0}, {"min", 0.0}, {"max", c_.h_max}, {"format", ".2f"}});
    inflows.push_back({{"name", kInflows[i]}, {"unit", "cm3/s"}, {"nominal", 0.0}, {"format", ".2f"}});
  }
  return {{"states", states},
          {"inputs",
           {{{"name", "v1"}, {"unit", "V"}, {"min", 0.0}, {"max", c_.v_max}, {"nominal", v_nominal}, {"format", ".3f"}},
            {{"name", "v2"}, {"unit", "V"}, {"min", 0.0}, {"max", c_.v_max}, {"nominal", v_nominal}, {"format", ".3f"}}}},
          {"disturbances", inflows}};
}

std::array<double, 4> QuadTank::free_rates(const double* x, const double* u, const double* d) const {
  std::array<double, 4> q_out{};
  for (int i = 0; i < 4; ++i) q_out[i] = c_.a[i] * std::sqrt(2.0 * c_.g * std::max(x[i], 0.0));
  const double q1 = c_.k[0] * u[0], q2 = c_.k[1] * u[1];
  return {(c_.gamma[0] * q1 + q_out[2] - q_out[0] + d[0]) / c_.A[0],
          (c_.gamma[1] * q2 + q_out[3] - q_out[1] + d[1]) / c_.A[1],
          ((1.0 - c_.gamma[1]) * q2 - q_out[2] + d[2]) / c_.A[2],
          ((1.0 - c_.gamma[0]) * q1 - q_out[3] + d[3]) / c_.A[3]};
}

bool QuadTank::held(double h, double r) const {
  return (h <= 0.0 && r < 0.0) || (h >= c_.h_max && r > 0.0);
}

void QuadTank::derivatives(double, const double* x, const double* u, const double* d, double* dxdt) {
  const auto r = free_rates(x, u, d);
  for (int i = 0; i < 4; ++i) dxdt[i] = held(x[i], r[i]) ? 0.0 : r[i];
}

bool QuadTank::jacobian(double, const double* x, const double* u, const double* d, double* jac) {
  // Row-major 4 x 6: d(dh1..dh4/dt) / d(h1..h4, v1, v2). The slope of the
  // outflow, a g / sqrt(2 g h), is unbounded at an empty tank; it is taken
  // at 1e-6 cm there. A tank held at a bound has a zero row.
  constexpr int n = 6;
  std::fill(jac, jac + 4 * n, 0.0);
  std::array<double, 4> slope{};
  for (int i = 0; i < 4; ++i) slope[i] = c_.a[i] * c_.g / std::sqrt(2.0 * c_.g * std::max(x[i], 1e-6));
  jac[0 * n + 0] = -slope[0] / c_.A[0];
  jac[0 * n + 2] = slope[2] / c_.A[0];
  jac[0 * n + 4] = c_.gamma[0] * c_.k[0] / c_.A[0];
  jac[1 * n + 1] = -slope[1] / c_.A[1];
  jac[1 * n + 3] = slope[3] / c_.A[1];
  jac[1 * n + 5] = c_.gamma[1] * c_.k[1] / c_.A[1];
  jac[2 * n + 2] = -slope[2] / c_.A[2];
  jac[2 * n + 5] = (1.0 - c_.gamma[1]) * c_.k[1] / c_.A[2];
  jac[3 * n + 3] = -slope[3] / c_.A[3];
  jac[3 * n + 4] = (1.0 - c_.gamma[0]) * c_.k[0] / c_.A[3];
  const auto r = free_rates(x, u, d);
  for (int i = 0; i < 4; ++i)
    if (held(x[i], r[i])) std::fill(jac + i * n, jac + (i + 1) * n, 0.0);
  return true;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::QuadTank, "quadtank", "0.1.0", quadtank_param_schema)
