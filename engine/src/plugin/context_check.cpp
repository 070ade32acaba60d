#include "plugin/context_check.hpp"

#include <cstdlib>
#include <stdexcept>

#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/schema_dir.hpp"

namespace arcmas {

namespace {

const char* definition_for(arcmas_kind kind) {
  switch (kind) {
    case ARCMAS_KIND_PLANT: return "plant";
    case ARCMAS_KIND_OPERATOR: return "operator";
    case ARCMAS_KIND_ORCHESTRATOR:
    case ARCMAS_KIND_CONTROLLER: return "arbiter";
    case ARCMAS_KIND_SUPERVISOR: return "supervisor";
    case ARCMAS_KIND_LLM: return "llm";
    default: return nullptr;
  }
}

}  // namespace

bool context_checks_enabled() {
#ifndef NDEBUG
  return true;
#else
  static const bool on = [] {
    const char* env = std::getenv("ARCMAS_CHECK_CONTEXT");
    return env && std::string(env) == "1";
  }();
  return on;
#endif
}

void check_host_context(arcmas_kind kind, const nlohmann::json& context, const std::string& plugin) {
  const char* definition = definition_for(kind);
  if (!definition) throw std::logic_error("no context schema for the kind of plugin '" + plugin + "'");
  static const nlohmann::json schemas = load_schema_file(schema_dir() / "context.schema.json");
  nlohmann::json schema = schemas;
  schema["allOf"] = nlohmann::json::array({{{"$ref", std::string("#/definitions/") + definition}}});
  Document doc;
  doc.json = context;
  try {
    validate_against(doc, schema);
  } catch (const ConfigError& e) {
    throw std::logic_error("the host's context for plugin '" + plugin + "' does not follow " +
                           "context.schema.json#/definitions/" + definition + ": " + e.what());
  }
}

void check_supervisor_snapshot(const nlohmann::json& snapshot) {
  static const nlohmann::json schema = load_schema_file(schema_dir() / "supervisor_snapshot.schema.json");
  Document doc;
  doc.json = snapshot;
  try {
    validate_against(doc, schema);
  } catch (const ConfigError& e) {
    throw std::logic_error(std::string("the host's supervisor snapshot does not follow supervisor_snapshot.schema.json: ") +
                           e.what());
  }
}

}  // namespace arcmas
