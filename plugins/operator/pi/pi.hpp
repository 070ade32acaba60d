/**
 * @file pi.hpp
 * @brief The "pi" operator: one PI loop proposing an unclipped MV value.
 */
#pragma once

#include <optional>
#include <string>

#include "arcmas/plugin.hpp"
#include "pi_block.hpp"

namespace arcmas::plugins {

class PiOperator : public sdk::Operator {
 public:
  PiOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  /** {"cv": the signal it controls}, for a supervisor's view of the agents. */
  // Without pb it classifies nothing: "reports_mode": false tells the host.
  nlohmann::json describe() const override { return {{"cv", cv_}, {"reports_mode", pb_.has_value()}}; }
  sdk::Proposal propose(const sdk::Observation& obs) override;
  void applied(SimTime t_us, double u_applied) override;
  nlohmann::json record() const override;
  /** record().dump(), written without building the document. */
  void write_record(std::string& out) const override;

  const PiBlock& block() const { return pi_; }

 private:
  PiBlock pi_;
  std::string cv_;
  std::size_t cv_index_{0};
  PiSetpoint sp_;
  std::optional<double> pb_;  // proportional band for the mode, in CV units
  bool proposed_{false};      // a proposal awaits its integrator step
  bool started_{false};       // propose() has been called at least once
  bool has_u_init_{false};
  double last_sp_{0.0};
  double last_y_{0.0};
};

}  // namespace arcmas::plugins
