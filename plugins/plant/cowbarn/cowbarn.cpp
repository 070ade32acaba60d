#include "cowbarn.hpp"

#include <string>

#include "cowbarn_schema.hpp"

namespace arcmas::plugins {

namespace {
double non_negative(const sdk::Params& p, const std::string& key, double fallback) {
  double v = p.number(key, fallback);
  if (!(v >= 0)) throw sdk::ParamError(p.path(key), "must be >= 0, got " + nlohmann::json(v).dump());
  return v;
}
}  // namespace

CowBarn::CowBarn(const sdk::Params& p, const sdk::Context&, sdk::Host&)
    : V_(p.positive("V", 3000.0)),
      n_cows_(non_negative(p, "n_cows", 80.0)),
      q_co2_(non_negative(p, "q_co2", 5e-5)),
      Q_cow_(non_negative(p, "Q_cow", 1000.0)),
      Q_max_(p.positive("Q_max", 15.0)),
      Q_min_(p.positive("Q_min", 0.5)),
      P_h_(non_negative(p, "P_h", 100000.0)),
      UA_(non_negative(p, "UA", 1500.0)),
      C_out_(non_negative(p, "C_out", 420.0)),
      T_out_(p.number("T_out", 5.0)),
      rho_(p.positive("rho", 1.2)),
      cp_(p.positive("cp", 1005.0)) {
  if (!(Q_max_ >= Q_min_))
    throw sdk::ParamError(p.path(p.has("Q_max") ? "Q_max" : "Q_min"),
                          "Q_max must not be below Q_min");
}

nlohmann::json CowBarn::describe() const {
  // "guess" seeds the engine's steady-state solve.
  return {{"states",
           {{{"name", "C"}, {"unit", "ppm"}, {"guess", C_out_}},
            {{"name", "T"}, {"unit", "degC"}, {"guess", T_out_}}}},
          {"inputs", {{{"name", "u1"}, {"unit", "%"}}, {{"name", "u2"}, {"unit", "%"}}}},
          {"disturbances",
           {{{"name", "T_out"}, {"unit", "degC"}, {"nominal", T_out_}},
            {{"name", "n_cows"}, {"unit", "-"}, {"nominal", n_cows_}},
            {{"name", "q_co2_extra"}, {"unit", "m3/s"}, {"nominal", 0.0}},
            {{"name", "UA_extra"}, {"unit", "W/K"}, {"nominal", 0.0}}}}};
}

void CowBarn::derivatives(double, const double* x, const double* u, const double* d,
                          double* dxdt) {
  const double C = x[0], T = x[1];
  const double T_out = d[0], n_cows = d[1], q_extra = d[2], UA_extra = d[3];
  const double Q_air = air_flow(u[0]);
  const double dT_out = T - T_out;
  dxdt[0] = (1e6 * (n_cows * q_co2_ + q_extra) + Q_air * (C_out_ - C)) / V_;
  dxdt[1] = (n_cows * Q_cow_ + P_h_ * u[1] / 100.0 - rho_ * cp_ * Q_air * dT_out -
             (UA_ + UA_extra) * dT_out) /
            (rho_ * cp_ * V_);
}

bool CowBarn::jacobian(double, const double* x, const double* u, const double* d, double* jac) {
  // Row-major 2 x 4: d(dC/dt, dT/dt) / d(C, T, u1, u2).
  const double Q_air = air_flow(u[0]);
  const double dQ_du1 = (Q_max_ - Q_min_) / 100.0;
  const double heat_capacity = rho_ * cp_ * V_;
  const double dT_out = x[1] - d[0];
  jac[0] = -Q_air / V_;
  jac[1] = 0.0;
  jac[2] = dQ_du1 * (C_out_ - x[0]) / V_;
  jac[3] = 0.0;
  jac[4] = 0.0;
  jac[5] = -(rho_ * cp_ * Q_air + UA_ + d[3]) / heat_capacity;
  jac[6] = -rho_ * cp_ * dQ_du1 * dT_out / heat_capacity;
  jac[7] = P_h_ / 100.0 / heat_capacity;
  return true;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::CowBarn, "cowbarn", "0.1.0", cowbarn_param_schema)
