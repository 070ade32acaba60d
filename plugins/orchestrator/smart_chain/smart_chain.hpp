/**
 * @file smart_chain.hpp
 * @brief The smart orchestrator: selector_chain's network, evaluated by the
 *        same code (SelectorNetwork), with three bounded behaviours that
 *        cannot change the priority order: dwell at MIN/MAX stages
 *        (DwellRule), trend anticipation on the agents' proposals and the
 *        guards on it (TrendBias). A supervisor may change the dwell and
 *        the trend gains through tunables()/set_tunables(). See README.md.
 */
#pragma once

#include <string>
#include <vector>

#include "arcmas/plugin.hpp"
#include "dwell_rule.hpp"
#include "selector_network.hpp"
#include "trend_bias.hpp"

namespace arcmas::plugins {

class SmartChain : public sdk::Orchestrator {
 public:
  /** The dwell's tunable (the paper's name; the YAML key is `dwell`). */
  static constexpr const char* kDwellName = "dwell_s";
  /** The bounds of a supervisor's dwell [s]. */
  static constexpr double kMinDwell = 10.0;
  static constexpr double kMaxDwell = 600.0;

  SmartChain(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override { return network_.describe(); }
  void arbitrate(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override;
  nlohmann::json record() const override;
  nlohmann::json tunables() const override;
  void set_tunables(const nlohmann::json& update) override;

  const std::vector<std::string>& elements() const { return network_.elements(); }
  const SelectorNetwork& network() const { return network_; }
  /** The proposals after the trend bias, of the last arbitration. */
  const std::vector<double>& adjusted() const { return adjusted_; }
  const TrendBias& trend() const { return trend_; }
  const DwellRule& dwell_rule() const { return dwell_; }
  double dwell_s() const { return dwell_s_; }

 private:
  SelectorNetwork network_;
  TrendBias trend_;
  DwellRule dwell_;
  double dwell_s_{0.0};
  std::vector<double> adjusted_;
};

}  // namespace arcmas::plugins
