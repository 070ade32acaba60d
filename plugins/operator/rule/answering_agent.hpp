/**
 * @file answering_agent.hpp
 * @brief What every agent that answers on top of the rule law (the llm and
 *        python operators) does alike once its answer is in: the guard of
 *        a safety override, sending the request, and the members of its
 *        record.
 *
 * An agent's answer, or the rule proposal it falls through to, becomes a
 * request (Lever B's term, clip, slew, clip) in the agent's own way; from
 * there on the steps are the same for every such agent, and written here.
 *
 * This header uses {fmt}: a plugin that includes it links fmt::fmt.
 */
#pragma once

#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arcmas/plugin.hpp"
#include "arcmas/time.hpp"
#include "poll_context.hpp"
#include "rule_law.hpp"

namespace arcmas::plugins::rule {

/** The guard's tolerance as a fraction of the agent's span: one step of a
 *  whole-percent intensity. An answer that lands within one step of the
 *  rule value (1 % of |u_saturate - u_idle|) agrees with it and is not
 *  counted as an override; the proposal is the rule value all the same. */
constexpr double kGuardTolerance = 0.01;

/** Whether a safety override's guard replaces @p u_answered by @p u_rule
 *  (and counts it): they differ by more than the tolerance above. */
inline bool guard_overrides(const Settings& law, double u_rule, double u_answered) {
  const double tolerance = kGuardTolerance * std::abs(law.u_saturate - law.u_idle) + 1e-9;
  return std::abs(u_rule - u_answered) > tolerance;
}

/** A request and the mode proposed with it. */
struct Request {
  double u{0.0};
  int mode{-1};
};

/** The guard of a safety override. With @p guarded (the agent is a safety
 *  override and its guard is on), the agent proposes @p rule_request, the
 *  rule value with Lever B's term, whatever its answer asked for: @p r
 *  becomes @p rule_request. When the answer differed from it by more than
 *  the tolerance (guard_overrides), the replacement is logged through
 *  @p host, the MV values printed by @p mv_text, and the call returns true
 *  for the agent to count it. */
template <class MvText>
bool guard(bool guarded, const Identity& id, const sdk::Host& host, SimTime t_us, const Request& rule_request,
           Request& r, MvText&& mv_text) {
  if (!guarded) return false;
  const bool replaced = guard_overrides(id.law, rule_request.u, r.u);
  if (replaced)
    host.info(fmt::format("{}: t = {} s: guard replaced the answered {} ({}) by the rule value {}", id.name,
                          t_us / kMicrosPerSecond, mv_text(r.u), mode_name(r.mode), mv_text(rule_request.u)));
  r = rule_request;
  return replaced;
}

/** Send @p r, at a poll that measured @p y: Lever B's next hold looks at
 *  it, and it is the next poll's previous request, trend base and mode in
 *  force. */
inline sdk::Proposal send(Law& law, PollContext& poll, double y, const Request& r) {
  law.note_sent(r.u);
  poll.sent(r.u, y, r.mode);
  return sdk::Proposal{r.u, r.mode, mode_name(r.mode)};
}

/** The record members every answering agent writes for its last poll
 *  @p last: its time, the rule quantities of its step, the answer's mode
 *  and rationale (null on a fall-through), the request after and before
 *  the guard, whether it fell through and why (@p fallback_reason, or
 *  nullptr), whether the guard replaced the answer, and the error text
 *  when there was one. The agent adds its own members. */
template <class Last>
nlohmann::json poll_record(const Last& last, const char* fallback_reason) {
  const Step& s = last.step;
  nlohmann::json r = {{"t", last.t},
                      {"y", s.y},
                      {"sp", s.sp},
                      {"v", s.v},
                      {"recommended_mode", mode_name(s.mode)},
                      {"mode", nullptr},
                      {"u_request", last.u_request},
                      {"u_answered", nullptr},
                      {"u_extra", s.u_extra},
                      {"e_int", s.e_int},
                      {"rationale", nullptr},
                      {"fallback", last.fallback},
                      {"fallback_reason", nullptr},
                      {"guard_applied", last.guard_applied}};
  if (last.answer) {
    r["mode"] = mode_name(last.answer->mode);
    r["rationale"] = last.answer->rationale;
  }
  if (last.u_answered) r["u_answered"] = *last.u_answered;
  if (fallback_reason) r["fallback_reason"] = fallback_reason;
  if (!last.error.empty()) r["error"] = last.error;
  return r;
}

}  // namespace arcmas::plugins::rule
