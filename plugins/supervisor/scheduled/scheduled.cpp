#include "scheduled.hpp"

#include "scheduled_supervisor_schema.hpp"

namespace arcmas::plugins {

sdk::RegimeRules ScheduledSupervisor::read_rules(const sdk::Params& params, const sdk::Context& context) {
  std::vector<sdk::RegimeRules::Bound> bounds;
  for (const auto& t : context.tunables()) bounds.push_back({t.name, t.min, t.max});
  if (!params.has("classification")) throw sdk::ParamError(params.path("classification"), "missing required parameter");
  return sdk::RegimeRules::parse(params.raw().at("classification"), params.path("classification"), context.cvs(),
                                 context.mvs(), bounds);
}

ScheduledSupervisor::ScheduledSupervisor(const sdk::Params& params, const sdk::Context& context, sdk::Host&)
    : rules_(read_rules(params, context)) {}

nlohmann::json ScheduledSupervisor::tick(SimTime, const nlohmann::json& snapshot) {
  last_ = rules_.classify(snapshot);
  return propose(last_.regime, rules_.parameters(last_.regime), last_.why);
}

nlohmann::json ScheduledSupervisor::record() const {
  return {{"rule", last_.rule >= 0 ? nlohmann::json(last_.rule + 1) : nlohmann::json("otherwise")}};
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::ScheduledSupervisor, "scheduled_supervisor", "0.1.0", scheduled_supervisor_param_schema)
