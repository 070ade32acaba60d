/**
 * @file rule.hpp
 * @brief The "rule" operator: a banded proportional request toward one
 *        constraint, with optional integral memory and a slew limit.
 */
#pragma once

#include "arcmas/plugin.hpp"
#include "rule_law.hpp"

namespace arcmas::plugins {

class RuleOperator : public sdk::Operator {
 public:
  RuleOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  sdk::Proposal propose(const sdk::Observation& obs) override;
  void applied(SimTime t_us, double u_applied) override;
  nlohmann::json record() const override;
  /** record().dump(), written without building the document. */
  void write_record(std::string& out) const override;

  const rule::Law& law() const { return law_; }
  const rule::Identity& identity() const { return id_; }

 private:
  rule::Identity id_;
  rule::Law law_;
  double u_rule_{0.0};  // the last proposal
};

}  // namespace arcmas::plugins
