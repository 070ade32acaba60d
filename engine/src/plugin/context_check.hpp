// The host's own check of the context it hands a plugin's create(): the
// context must follow schemas/context.schema.json for the plugin's kind.
// A failure is a bug of the host, not of the user's input; the check runs
// in debug builds and whenever ARCMAS_CHECK_CONTEXT=1 (the tests set it).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "arcmas/abi.h"

namespace arcmas {

/** Whether contexts are checked in this process. */
bool context_checks_enabled();

/** std::logic_error naming @p plugin and the first violation if @p context
 *  does not follow the schema of @p kind. */
void check_host_context(arcmas_kind kind, const nlohmann::json& context, const std::string& plugin);

/** The same for a supervisor's snapshot (schemas/supervisor_snapshot.schema.json). */
void check_supervisor_snapshot(const nlohmann::json& snapshot);

}  // namespace arcmas
