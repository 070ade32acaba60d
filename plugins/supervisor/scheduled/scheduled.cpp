#include "scheduled.hpp"

#include "scheduled_supervisor_schema.hpp"

namespace arcmas::plugins {

ScheduledSupervisor::ScheduledSupervisor(const sdk::Params& params, const sdk::Context& context, sdk::Host&)
    : rules_(sdk::read_regime_rules(params, context)) {}

nlohmann::json ScheduledSupervisor::tick(SimTime, const nlohmann::json& snapshot) {
  last_ = rules_.classify(snapshot);
  return propose(last_.regime, rules_.parameters(last_.regime), last_.why);
}

nlohmann::json ScheduledSupervisor::record() const {
  return {{"rule", last_.rule >= 0 ? nlohmann::json(last_.rule + 1) : nlohmann::json("otherwise")}};
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::ScheduledSupervisor, "scheduled_supervisor", "0.1.0", scheduled_supervisor_param_schema)
