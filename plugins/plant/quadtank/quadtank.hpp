/**
 * @file quadtank.hpp
 * @brief The quadruple-tank process of K. H. Johansson, "The quadruple-tank
 *        process: a multivariable laboratory process with an adjustable
 *        zero", IEEE Transactions on Control Systems Technology 8(3),
 *        456-465, 2000.
 *
 * Four tanks; pump i (voltage v_i) sends gamma_i of its flow k_i v_i to a
 * lower tank and the rest to the upper tank on the other side; each upper
 * tank drains into the lower tank below it:
 *
 *   A1 dh1/dt = -a1 sqrt(2 g h1) + a3 sqrt(2 g h3) + gamma1 k1 v1 + q_d1
 *   A2 dh2/dt = -a2 sqrt(2 g h2) + a4 sqrt(2 g h4) + gamma2 k2 v2 + q_d2
 *   A3 dh3/dt = -a3 sqrt(2 g h3) + (1 - gamma2) k2 v2             + q_d3
 *   A4 dh4/dt = -a4 sqrt(2 g h4) + (1 - gamma1) k1 v1             + q_d4
 *
 * Units: cm, s, V (areas in cm2, flows in cm3/s, g in cm/s2), as in the
 * paper's tables. The states are the levels themselves (the paper's sensor
 * gain kc only scales the outputs and changes neither the zeros nor the
 * relative gains). The disturbances q_d1..q_d4 are extra inflows into each
 * tank, nominal 0.
 *
 * Bounds. A tank is empty at h = 0 and overflows at h = h_max: a level at
 * or below 0 has no outflow (the root is taken of max(h, 0), so it is never
 * NaN) and does not fall further, and a level at or above h_max does not
 * rise further (the excess spills).
 *
 * The two operating points of the paper are selected by
 * `operating_point`: minimum_phase (P-, gamma = 0.70, 0.60) or
 * nonminimum_phase (P+, gamma = 0.43, 0.34), each with its own pump gains;
 * gamma1, gamma2, k1, k2 given explicitly override the point's values.
 */
#pragma once

#include <array>

#include "arcmas/plugin.hpp"

namespace arcmas::plugins {

/** The physical constants of the process. */
struct QuadTankConstants {
  std::array<double, 4> A{28.0, 32.0, 28.0, 32.0};      ///< cross-sections [cm2]
  std::array<double, 4> a{0.071, 0.057, 0.071, 0.057};  ///< outlet holes [cm2]
  std::array<double, 2> k{3.33, 3.35};                  ///< pump gains [cm3/(V s)]
  std::array<double, 2> gamma{0.70, 0.60};              ///< valve splits [-]
  double g{981.0};                                      ///< [cm/s2]
  double h_max{20.0};                                   ///< overflow level [cm]
  double v_max{10.0};                                   ///< top of the pump range [V]
};

class QuadTank : public sdk::Plant {
 public:
  QuadTank(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  void derivatives(double t, const double* x, const double* u, const double* d,
                   double* dxdt) override;
  bool jacobian(double t, const double* x, const double* u, const double* d,
                double* jac) override;

  const QuadTankConstants& constants() const { return c_; }

  /** The closed-form steady state for constant pump voltages and no
   *  disturbance: each tank's outflow equals its inflow. */
  std::array<double, 4> steady_state(double v1, double v2) const;

 private:
  /** dh/dt before the bounds are applied. */
  std::array<double, 4> free_rates(const double* x, const double* u, const double* d) const;
  /** Whether a tank at level h is held at a bound for the rate r. */
  bool held(double h, double r) const;

  QuadTankConstants c_;
  double v_guess_{3.0};  ///< pump voltages the steady-state guess is taken at [V]
};

}  // namespace arcmas::plugins
