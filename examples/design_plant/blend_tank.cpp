// A syrup blending tank: a concentrate and water flow in through two valves,
// the blend drains by gravity through a downstream valve. Two states, the
// level h and the blend's concentration c, well mixed:
//   q_c = qc_max u_conc / 100,  q_w = qw_max u_water / 100
//   q_out = k_out (draw / 100) sqrt(h)
//   dh/dt = (q_c + q_w - q_out) / A
//   dc/dt = (q_c (c_feed - c) - q_w c) / (A h)
// (the water carries no sugar). Both valves raise the level; the concentrate
// raises c and the water lowers it, so the two loops interact and which MV
// should hold which CV depends on the blend's strength (the RGA's diagonal
// for concentrate->c is 1 - c / c_feed). The concentrate's strength c_feed
// and the downstream valve's opening draw are disturbances.
#include <algorithm>
#include <cmath>

#include "arcmas/sdk/plugin.hpp"
#include "blend_tank_schema.hpp"

namespace {

class BlendTank : public arcmas::sdk::Plant {
 public:
  BlendTank(const arcmas::sdk::Params& p, const arcmas::sdk::Context&, arcmas::sdk::Host&)
      : area_(p.positive("area", 2.0)),
        k_out_(p.positive("k_out", 0.01)),
        qc_max_(p.positive("qc_max", 0.005)),
        qw_max_(p.positive("qw_max", 0.016)),
        c_feed_(p.positive("c_feed", 600.0)) {}

  nlohmann::json describe() const override {
    return {{"states",
             {{{"name", "h"}, {"unit", "m"}, {"guess", 1.0}, {"scale", 1.0}, {"min", 0.01}, {"max", 4.0}, {"format", ".3f"}},
              {{"name", "c"}, {"unit", "g/L"}, {"guess", 120.0}, {"scale", 100.0}, {"min", 0.0}, {"max", 1000.0}, {"format", ".1f"}}}},
            {"inputs",
             {{{"name", "u_conc"}, {"unit", "%"}, {"min", 0.0}, {"max", 100.0}},
              {{"name", "u_water"}, {"unit", "%"}, {"min", 0.0}, {"max", 100.0}}}},
            {"disturbances",
             {{{"name", "c_feed"}, {"unit", "g/L"}, {"nominal", c_feed_}},
              {{"name", "draw"}, {"unit", "%"}, {"nominal", 100.0}}}}};
  }

  void derivatives(double, const double* x, const double* u, const double* d, double* dxdt) override {
    const Flows f = flows(x, u, d);
    dxdt[0] = (f.q_c + f.q_w - f.q_out) / area_;
    dxdt[1] = (f.q_c * (d[0] - x[1]) - f.q_w * x[1]) / (area_ * f.h);
  }

  // Row-major, 2 x 4: d(dx/dt) by h, c, then u_conc, u_water.
  bool jacobian(double, const double* x, const double* u, const double* d, double* jac) override {
    const Flows f = flows(x, u, d);
    const double k = k_out_ * d[1] / 100.0;
    const double vol = area_ * f.h;
    const double num = f.q_c * (d[0] - x[1]) - f.q_w * x[1];
    const bool floor = x[0] <= 1e-6;  // h is held at the floor below it
    jac[0] = floor ? 0.0 : -k / (2.0 * std::sqrt(f.h) * area_);
    jac[1] = 0.0;
    jac[2] = qc_max_ / 100.0 / area_;
    jac[3] = qw_max_ / 100.0 / area_;
    jac[4] = floor ? 0.0 : -num / (vol * f.h);
    jac[5] = -(f.q_c + f.q_w) / vol;
    jac[6] = qc_max_ / 100.0 * (d[0] - x[1]) / vol;
    jac[7] = -qw_max_ / 100.0 * x[1] / vol;
    return true;
  }

 private:
  struct Flows {
    double h, q_c, q_w, q_out;
  };
  Flows flows(const double* x, const double* u, const double* d) const {
    const double h = std::max(x[0], 1e-6);
    return {h, qc_max_ * u[0] / 100.0, qw_max_ * u[1] / 100.0,
            k_out_ * d[1] / 100.0 * std::sqrt(h)};
  }

  double area_, k_out_, qc_max_, qw_max_, c_feed_;
};

}  // namespace

ARCMAS_PLUGIN(BlendTank, "blend_tank", "1.0.0", blend_tank_param_schema)
