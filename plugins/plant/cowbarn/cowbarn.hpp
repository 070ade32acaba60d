/**
 * @file cowbarn.hpp
 * @brief A dairy barn: CO2 concentration C [ppm] and air temperature T [degC]
 *        driven by the fan (u1 [%]) and the heater (u2 [%]).
 *
 *   V dC/dt          = 1e6*(n_cows*q_co2 + q_co2_extra) + Q_air*(C_out - C)
 *   rho*cp*V dT/dt   = n_cows*Q_cow + P_h*u2/100 - rho*cp*Q_air*(T - T_out)
 *                      - (UA + UA_extra)*(T - T_out)
 *   Q_air            = Q_min + (Q_max - Q_min)*u1/100
 *
 * Disturbances, in order: T_out [degC], n_cows [-], q_co2_extra [m3/s],
 * UA_extra [W/K]. The inputs are the values after the actuator lag.
 */
#pragma once

#include "arcmas/plugin.hpp"

namespace arcmas::plugins {

class CowBarn : public sdk::Plant {
 public:
  CowBarn(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  void derivatives(double t, const double* x, const double* u, const double* d,
                   double* dxdt) override;
  bool jacobian(double t, const double* x, const double* u, const double* d,
                double* jac) override;

 private:
  explicit CowBarn(const sdk::Params& filled);  // params with the schema's defaults
  double air_flow(double u1) const { return Q_min_ + (Q_max_ - Q_min_) * u1 / 100.0; }

  double V_, n_cows_, q_co2_, Q_cow_, Q_max_, Q_min_, P_h_, UA_, C_out_, T_out_, rho_, cp_;
};

}  // namespace arcmas::plugins
