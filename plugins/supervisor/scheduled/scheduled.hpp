/**
 * @file scheduled.hpp
 * @brief The "scheduled_supervisor": a deterministic parameter scheduler
 *        with no LLM. At every tick it classifies the host's snapshot with
 *        the rules its params declare and answers with the table's
 *        parameters for that regime (sdk::RegimeRules, shared with the
 *        emulated backend's supervisor answers).
 */
#pragma once

#include <string>

#include "arcmas/plugin.hpp"
#include "arcmas/toolkit/regime_rules.hpp"

namespace arcmas::plugins {

class ScheduledSupervisor : public sdk::Supervisor {
 public:
  ScheduledSupervisor(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  nlohmann::json tick(SimTime t_us, const nlohmann::json& snapshot) override;
  nlohmann::json record() const override;

 private:
  sdk::RegimeRules rules_;
  sdk::RegimeRules::Result last_;
};

}  // namespace arcmas::plugins
