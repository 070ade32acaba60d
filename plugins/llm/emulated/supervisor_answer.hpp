/**
 * @file supervisor_answer.hpp
 * @brief The emulated stand-in's answers to supervisor requests: a request
 *        whose "context" has "kind": "supervisor" is answered from that
 *        context alone (never from the rendered text), with the rules and
 *        table it carries (sdk::RegimeRules, the scheduled supervisor's
 *        code): the regime the rules give for the snapshot and that
 *        regime's parameters. The rationale starts "[emulated] " and is cut
 *        to the request's rationale_max characters. No fault is injected.
 */
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas::plugins::emulated {

/** Whether @p request is a supervisor's. */
bool is_supervisor_request(const nlohmann::json& request);

/** The answer text for a supervisor request, or empty with @p error set
 *  when its context lacks what the answer needs. */
std::optional<std::string> supervisor_answer(const nlohmann::json& request, std::string& error);

}  // namespace arcmas::plugins::emulated
