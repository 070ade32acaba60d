// The continuous system the integrator advances: the plant plugin's states
// followed by one first-order actuator-lag state per lagged MV. The plant
// sees the lagged values as its inputs; disturbances come from their
// profiles (piecewise-constant ones are cached between breakpoints).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "plant/integrator.hpp"
#include "plugin/plugin_instance.hpp"
#include "plant/profile.hpp"

namespace arcmas {

class PlantSystem final : public OdeSystem {
 public:
  /** @p lags_s: one time constant per plant input (0 = no lag). Profiles
   *  are owned by the caller and must outlive this object. Pass
   *  @p analytic_jacobian = plant.has_jacobian() to give the solver the
   *  plant's Jacobian; false leaves it to finite differences. */
  PlantSystem(const PlantInstance& plant, std::size_t n_states, std::vector<double> lags_s,
              std::vector<const Profile*> disturbances, bool analytic_jacobian);

  std::size_t size() const override { return n_states_ + lagged_.size(); }
  void rhs(double t, const double* x, double* dxdt) override;
  bool has_jacobian() const override { return analytic_; }
  void jacobian(double t, const double* x, double* jac) override;

  /** The commands entering the actuators (held between events). */
  void set_commands(const std::vector<double>& u) { commands_ = u; }
  const std::vector<double>& commands() const { return commands_; }
  /** Re-read the piecewise-constant disturbances at @p t_us (after a breakpoint). */
  void refresh_disturbances(SimTime t_us);
  /** Disturbance values at time @p t_s (continuous ones interpolated). */
  void disturbances_at(double t_s, std::vector<double>& out) const;

  /** The inputs the plant sees for state @p x: lag states or raw commands. */
  void plant_inputs(const double* x, double* u) const;
  /** Index of MV @p i's lag state in the full state vector, or -1. */
  int lag_index(std::size_t i) const { return lag_state_[i]; }

 private:
  const PlantInstance& plant_;
  std::size_t n_states_;
  std::vector<double> lags_s_;
  std::vector<std::size_t> lagged_;  // input indices that have a lag
  std::vector<int> lag_state_;       // per input: its state index or -1
  std::vector<const Profile*> profiles_;
  std::vector<std::size_t> continuous_;  // disturbances evaluated at every call
  std::vector<double> commands_;
  std::vector<double> d_;
  std::vector<double> u_scratch_, d_scratch_, jac_scratch_;
  bool analytic_;
};

}  // namespace arcmas
