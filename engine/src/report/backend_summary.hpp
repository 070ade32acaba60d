// Which LLM backend and model answer which role of a run, in a few words
// for a table row, with the emulated stand-in marked as such.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

struct BackendSummary {
  std::string text;                         // e.g. "operators: emulated (stand-in); supervisor: openai_compat qwen2.5-7b"
  std::vector<std::string> stand_in_roles;  // the roles the emulated stand-in answered
};

/** From a run manifest (or what validate_run returns): its config's
 *  llm_backends and the backends each plugin asks (plugins[].backends).
 *  Agents are grouped as "operators"; other roles keep their name
 *  (controller, supervisor). "none (no LLM)" when no plugin asks one. */
BackendSummary summarize_backends(const nlohmann::json& manifest);

}  // namespace arcmas
