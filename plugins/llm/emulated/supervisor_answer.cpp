#include "supervisor_answer.hpp"

#include "arcmas/toolkit/llm_failure.hpp"
#include "arcmas/toolkit/regime_rules.hpp"

namespace arcmas::plugins::emulated {

bool is_supervisor_request(const nlohmann::json& request) {
  return request.is_object() && request.contains("context") && request.at("context").is_object() &&
         request.at("context").value("kind", std::string{}) == "supervisor";
}

std::optional<std::string> supervisor_answer(const nlohmann::json& request, std::string& error) {
  const auto& c = request.at("context");
  if (!c.contains("snapshot") || !c.contains("classification") || !c.contains("tunables") ||
      !c.at("tunables").is_array()) {
    error = "the supervisor request's context lacks snapshot, classification or tunables";
    return std::nullopt;
  }
  try {
    const auto rules = sdk::RegimeRules::from_json(c.at("classification"));
    const auto result = rules.classify(c.at("snapshot"));
    const auto& row = rules.parameters(result.regime);
    nlohmann::ordered_json a;
    a[c.value("regime_field", std::string("mode"))] = result.regime;
    for (const auto& t : c.at("tunables")) {
      const std::string name = t.get<std::string>();
      if (!row.contains(name)) {
        error = "the table gives no value for tunable '" + name + "'";
        return std::nullopt;
      }
      a[name] = row.at(name);
    }
    const auto max = c.value("rationale_max", static_cast<std::int64_t>(240));
    a["rationale"] = sdk::llm::first_chars("[emulated] " + result.why, static_cast<std::size_t>(std::max<std::int64_t>(max, 0)));
    return a.dump();
  } catch (const std::exception& e) {
    error = std::string("the supervisor request's classification is unusable: ") + e.what();
    return std::nullopt;
  }
}

}  // namespace arcmas::plugins::emulated
