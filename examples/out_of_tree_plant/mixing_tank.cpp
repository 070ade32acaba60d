// An example plant written against the installed arcmas SDK: an open tank of
// cross-section A fed through a valve and drained by gravity, its contents
// warmed by an immersed element.
//   dh/dt = (q_in - k_out sqrt(h)) / A,             q_in = q_max * valve / 100
//   dT/dt = (q_in (T_feed - T) + P / rho_cp) / (A h), P = 1000 * power [W],
// the element's power given in kW over 0..p_max/1000
// Inputs are in % of their range (0 to 100); the inflow temperature T_feed is
// a disturbance.
#include <algorithm>
#include <cmath>

#include "arcmas/sdk/plugin.hpp"
#include "mixing_tank_schema.hpp"

namespace {

class MixingTank : public arcmas::sdk::Plant {
 public:
  MixingTank(const arcmas::sdk::Params& p, const arcmas::sdk::Context&, arcmas::sdk::Host&)
      : area_(p.positive("area", 1.0)), k_out_(p.positive("k_out", 0.02)), q_max_(p.positive("q_max", 0.05)), p_max_(p.positive("p_max", 2.0e6)), rho_cp_(p.positive("rho_cp", 4.18e6)), t_feed_(p.number("T_feed", 15.0)) {}

  nlohmann::json describe() const override {
    // guess/scale/min/max steer and check the steady-state solve; an input's
    // min/max is its range in its unit (the valve in %, the power in kW);
    // format is how agents print the value in prompts.
    return {{"states",
             {{{"name", "h"}, {"unit", "m"}, {"guess", 1.0}, {"scale", 1.0}, {"min", 0.01}, {"max", 5.0}, {"format", ".3f"}},
              {{"name", "T"}, {"unit", "degC"}, {"guess", 20.0}, {"scale", 10.0}, {"min", 0.0}, {"max", 100.0}, {"format", ".2f"}}}},
            {"inputs",
             {{{"name", "valve"}, {"unit", "%"}, {"min", 0.0}, {"max", 100.0}},
              {{"name", "power"}, {"unit", "kW"}, {"min", 0.0}, {"max", p_max_ / 1000.0}, {"format", ".0f"}}}},
            {"disturbances", {{{"name", "T_feed"}, {"unit", "degC"}, {"nominal", t_feed_}}}}};
  }

  void derivatives(double, const double* x, const double* u, const double* d, double* dxdt) override {
    const double h = std::max(x[0], 1e-6);
    const double q_in = q_max_ * u[0] / 100.0;
    dxdt[0] = (q_in - k_out_ * std::sqrt(h)) / area_;
    dxdt[1] = (q_in * (d[0] - x[1]) + 1000.0 * u[1] / rho_cp_) / (area_ * h);
  }

 private:
  double area_, k_out_, q_max_, p_max_, rho_cp_, t_feed_;
};

}  // namespace

ARCMAS_PLUGIN(MixingTank, "mixing_tank", "1.0.0", mixing_tank_param_schema)
