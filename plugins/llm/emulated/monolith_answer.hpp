/**
 * @file monolith_answer.hpp
 * @brief The emulated stand-in's answers to a monolithic controller's
 *        requests (a "context" with "kind": "monolith"), read from that
 *        context alone, never from the rendered text. It is a plausible
 *        single-context policy, not a language model and not a selector
 *        chain:
 *
 *   - each constraint k has a demand d_k in [0, 1], linear over two of its
 *     bands centred on its bound: 0 when the CV is a band or more on the
 *     safe side, 1/2 at the bound, 1 a band or more past it;
 *   - each constraint pulls every MV that helps it towards that MV's helping
 *     end of its range: target_k = default + d_k (end - default);
 *   - per MV the pulls are averaged with weights d_k / rank_k over the
 *     constraints with d_k > 0 (the MV's default when there is none), so a
 *     higher-priority constraint counts more but never overrides the others
 *     outright, as a MIN/MAX stage would;
 *   - the command is that value as a whole percent of the MV's range.
 *
 * Nothing in it is fitted to any result. The rationale starts "[emulated] "
 * and is cut to the request's rationale_max characters. No fault is injected.
 */
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas::plugins::emulated {

/** Whether @p request is a monolithic controller's. */
bool is_monolith_request(const nlohmann::json& request);

/** The answer text for a monolith request, or empty with @p error set when
 *  its context lacks what the answer needs. */
std::optional<std::string> monolith_answer(const nlohmann::json& request, std::string& error);

}  // namespace arcmas::plugins::emulated
