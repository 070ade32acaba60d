#include "cowbarn.hpp"

#include <string>

#include "cowbarn_schema.hpp"

namespace arcmas::plugins {

namespace {

const nlohmann::json& param_schema() {
  static const nlohmann::json schema = nlohmann::json::parse(cowbarn_param_schema);
  return schema;
}

double non_negative(const sdk::Params& p, const std::string& key) {
  double v = p.number(key);
  if (!(v >= 0)) throw sdk::ParamError(p.path(key), "must be >= 0, got " + nlohmann::json(v).dump());
  return v;
}

}  // namespace

// Every parameter has a default in the schema; the host fills them in, and
// with_defaults() does the same when the plant is made without the host.
CowBarn::CowBarn(const sdk::Params& params, const sdk::Context&, sdk::Host&)
    : CowBarn(params.with_defaults(param_schema())) {}

CowBarn::CowBarn(const sdk::Params& p)
    : V_(p.positive("V")),
      n_cows_(non_negative(p, "n_cows")),
      q_co2_(non_negative(p, "q_co2")),
      Q_cow_(non_negative(p, "Q_cow")),
      Q_max_(p.positive("Q_max")),
      Q_min_(p.positive("Q_min")),
      P_h_(non_negative(p, "P_h")),
      UA_(non_negative(p, "UA")),
      C_out_(non_negative(p, "C_out")),
      T_out_(p.number("T_out")),
      rho_(p.positive("rho")),
      cp_(p.positive("cp")) {
  if (!(Q_max_ >= Q_min_)) {
    // Both keys are present (defaults are filled in), so presence cannot
    // tell which one the user wrote. A Q_max still at its default was not
    // the one moved: point at Q_min then.
    const bool q_max_default =
        Q_max_ == param_schema().at("properties").at("Q_max").at("default").get<double>();
    throw sdk::ParamError(p.path(q_max_default ? "Q_min" : "Q_max"), "Q_max must not be below Q_min");
  }
}

nlohmann::json CowBarn::describe() const {
  // "guess" seeds the engine's steady-state solve. Both actuators run over
  // 0..100 % of their capacity; the heater's nominal is off (0 %), the fan
  // has none (where it starts is the scenario's choice, e.g. u0). "format": how prompts print the value
  // (CO2 to 0.1 ppm, temperatures to 0.01 K, as the paper's prompts do).
  return {{"states",
           {{{"name", "C"}, {"unit", "ppm"}, {"guess", C_out_}, {"format", ".1f"}},
            {{"name", "T"}, {"unit", "degC"}, {"guess", T_out_}, {"format", ".2f"}}}},
          {"inputs",
           {{{"name", "u1"}, {"unit", "%"}, {"min", 0.0}, {"max", 100.0}, {"format", ".1f"}},
            {{"name", "u2"}, {"unit", "%"}, {"min", 0.0}, {"max", 100.0}, {"nominal", 0.0}, {"format", ".1f"}}}},
          {"disturbances",
           {{{"name", "T_out"}, {"unit", "degC"}, {"nominal", T_out_}, {"format", ".1f"}},
            {{"name", "n_cows"}, {"unit", "-"}, {"nominal", n_cows_}, {"format", ".0f"}},
            {{"name", "q_co2_extra"}, {"unit", "m3/s"}, {"nominal", 0.0}, {"format", ".3g"}},
            {{"name", "UA_extra"}, {"unit", "W/K"}, {"nominal", 0.0}, {"format", ".0f"}}}}};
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
