// Which LLM backend and model answer which role of a run, in a few words
// for a table row, with a stand-in marked as such: a backend whose plugin
// says so in its parameter schema ("x-arcmas-stand-in"), which the run's
// manifest records as "stand_in" in the backend's plugin entry.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

struct BackendSummary {
  std::string text;                           // e.g. "operators: emulated (stand-in); supervisor: openai_compat qwen2.5-7b"
  std::vector<std::string> stand_in_roles;    // the roles a stand-in answered
  std::vector<std::string> stand_in_plugins;  // the stand-in plugins that answered them, such as emulated
};

/** From a run manifest (or what validate_run returns): its config's
 *  llm_backends, the backends each plugin asks (plugins[].backends) and
 *  the backends' own entries (plugins[] of role "llm:<name>").
 *  Agents are grouped as "operators"; other roles keep their name
 *  (controller, supervisor). "none (no LLM)" when no plugin asks one. */
BackendSummary summarize_backends(const nlohmann::json& manifest);

}  // namespace arcmas
