#include "report/backend_summary.hpp"

#include <algorithm>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace arcmas {

BackendSummary summarize_backends(const nlohmann::json& manifest) {
  const nlohmann::json config = manifest.value("config", nlohmann::json::object());
  const nlohmann::json backends = config.value("llm_backends", nlohmann::json::object());
  std::vector<std::string> roles;  // in the manifest's order: operators, controller, supervisor
  std::map<std::string, std::vector<std::string>> used;
  BackendSummary out;
  std::set<std::string> stand_ins;  // the backends whose plugin says it is a stand-in
  for (const auto& p : manifest.value("plugins", nlohmann::json::array())) {
    const std::string role = p.value("role", std::string());
    if (role.rfind("llm:", 0) == 0) {
      if (p.value("stand_in", false)) stand_ins.insert(role.substr(4));
      continue;
    }
    if (!p.contains("backends")) continue;
    const std::string group = role.rfind("agent:", 0) == 0 ? "operators" : role;
    if (!used.count(group)) roles.push_back(group);
    auto& names = used[group];
    for (const auto& b : p.at("backends"))
      if (b.is_string() && std::find(names.begin(), names.end(), b.get<std::string>()) == names.end())
        names.push_back(b.get<std::string>());
  }
  std::vector<std::string> parts;
  for (const auto& role : roles) {
    std::vector<std::string> models;
    bool stand_in = false;
    for (const auto& name : used[role]) {
      const nlohmann::json spec = backends.value(name, nlohmann::json::object());
      const std::string plugin = spec.value("plugin", std::string("?"));
      if (stand_ins.count(name)) {
        stand_in = true;
        models.push_back(fmt::format("{} (stand-in)", plugin));
        if (std::find(out.stand_in_plugins.begin(), out.stand_in_plugins.end(), plugin) == out.stand_in_plugins.end())
          out.stand_in_plugins.push_back(plugin);
      } else if (spec.contains("model") && spec.at("model").is_string()) {
        models.push_back(fmt::format("{} {}", plugin, spec.at("model").get<std::string>()));
      } else {
        models.push_back(plugin);
      }
    }
    parts.push_back(fmt::format("{}: {}", role, fmt::join(models, ", ")));
    if (stand_in) out.stand_in_roles.push_back(role);
  }
  out.text = parts.empty() ? "none (no LLM)" : fmt::format("{}", fmt::join(parts, "; "));
  return out;
}

}  // namespace arcmas
