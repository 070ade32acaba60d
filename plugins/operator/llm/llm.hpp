/**
 * @file llm.hpp
 * @brief The "llm" operator: an agent that asks an LLM for its regime and
 *        intensity at every poll, on top of the rule law it shares with the
 *        "rule" operator.
 *
 * Per poll:
 *  - the rule quantities (v, recommended mode, alpha, Lever-B integral) are
 *    computed by rule_law.hpp, exactly as the rule operator does;
 *  - a prompt goes to the named backend: three templates the architecture
 *    declares (a system message, the agent's identity, its state at this
 *    poll), rendered with the values listed in prompt_fields(), which also
 *    travel as data in the request's "context";
 *  - a valid answer {"mode","intensity","rationale"} is mapped to a request
 *    (Lever A), the Lever-B term is added, then clip, slew, clip;
 *  - Lever C, off by default: with `hysteresis` h > 0 a mode change the
 *    answer asks for takes effect only once v is more than h outside the
 *    zone of the mode in force (otherwise that mode and its request stay);
 *    with `continuous_target` the answer may carry "u_target", a request
 *    between u_idle and u_saturate that replaces Lever A's, Lever B's term
 *    added to it as to any request;
 *  - anything else falls through to the rule proposal, counted under its
 *    reason (transport, timeout, http_status, malformed_json, schema,
 *    out_of_range, too_large) and logged;
 *  - a safety-override agent with its guard on proposes the rule value
 *    whatever the answer was.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "arcmas/plugin.hpp"
#include "arcmas/toolkit/prompt_template.hpp"
#include "poll_context.hpp"
#include "rule_law.hpp"

namespace valijson {
class Schema;
}

namespace arcmas::plugins {

class LlmOperator : public sdk::Operator {
 public:
  LlmOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  ~LlmOperator() override;
  LlmOperator(LlmOperator&&) noexcept;
  LlmOperator& operator=(LlmOperator&&) noexcept;

  nlohmann::json describe() const override;
  sdk::Proposal propose(const sdk::Observation& obs) override;
  void applied(SimTime t_us, double u_applied) override;
  nlohmann::json record() const override;
  nlohmann::json counters() const override;

  /** The placeholders the prompt templates may use. */
  static const sdk::PromptFields& prompt_fields();
  /** The answer schema as built in (schemas/operator_output.schema.json). */
  static const nlohmann::json& output_schema();
  /** The built-in schema as an agent sends it and checks answers with:
   *  u_target is offered only to an agent that reads it (Lever C's
   *  continuous target); without it, the schema is the one an agent
   *  without Lever C always sent, and an answer that gives u_target is
   *  refused as any unknown field is. */
  static nlohmann::json answer_schema(bool continuous_target);

  /** The request of the last poll (JSON text), for tests and debugging. */
  const std::string& last_request() const { return last_request_; }
  const rule::Law& law() const { return law_; }
  const rule::Identity& identity() const { return id_; }

 private:
  struct Answer {
    int mode{-1};
    int intensity_pct{0};  ///< whole percent of the way from u_idle to u_saturate
    std::string rationale;
    std::optional<double> u_target;  ///< Lever C: the request on the continuous axis [MV unit]
  };
  /** What the last poll did, for record(). */
  struct Last {
    double t{0.0};
    rule::Step step;
    std::optional<Answer> answer;
    double u_request{0.0};
    // The request the answer asked for (Lever A, u_extra, slew, clip),
    // before the guard; none when the poll fell through.
    std::optional<double> u_answered;
    bool fallback{false};
    std::optional<std::string> fallback_reason;
    std::string error;  // the backend's error text, or what was wrong with the answer
    bool guard_applied{false};
    double latency_s{0.0};
    std::uint32_t attempts{0};
    std::optional<std::string> request_hash;
    int flips{0};
    bool oscillating{false};
    bool held{false};  // Lever C: the hysteresis kept the mode in force against the answer
  };

  /** Parse and validate an answer; on failure set @p reason (the index of
   *  malformed_json, schema or out_of_range among the fall-through reasons)
   *  and @p detail (what exactly was wrong) and return nothing. */
  std::optional<Answer> parse_answer(const std::string& text, std::size_t& reason,
                                     std::string& detail) const;
  double lever_a(const Answer& a) const;
  /** Lever C: whether @p v lies more than the hysteresis margin outside
   *  the zone of @p mode, so that a change away from it may take effect. */
  bool may_leave(int mode, double v) const;
  /** Lever C is on (hysteresis or the continuous target). */
  bool lever_c() const { return hysteresis_ > 0.0 || continuous_target_; }
  /** An MV value in the MV's format and unit, for log lines. */
  std::string mv_text(double u) const;

  rule::Identity id_;
  rule::Law law_;
  sdk::Host host_;
  std::string mv_spec_;  // "{:SPEC}" of the MV's format
  std::string backend_;
  std::size_t history_n_{12};
  int oscillation_flips_{5};
  std::int64_t max_tokens_{200};
  bool safety_override_{false};
  bool guard_{true};
  double hysteresis_{0.0};         // Lever C: margin of the mode transitions [CV units], 0 = off
  bool continuous_target_{false};  // Lever C: the answer's u_target is the request
  uint32_t call_flags_{0};         // ARCMAS_LLM_CALL_HASH_UNREAD when no record is kept
  nlohmann::json schema_json_;
  bool custom_schema_{false};  // output_schema names a file: every answer is validated against it
  std::unique_ptr<valijson::Schema> schema_;
  sdk::PromptTemplate system_, identity_, state_;

  rule::PollContext poll_;  // the values the templates render
  std::string last_request_;
  /** A message's text and the same quoted as a JSON string: the system and
   *  identity messages seldom change between polls, and quoting several
   *  kilobytes was a large share of a call's cost. */
  struct QuotedMessage {
    std::string text, quoted;
    std::string rendered;  // this poll's text, its storage reused
    bool constant{false};  // the template names no field: rendered once
    void append(std::string& out, const sdk::PromptTemplate& t, const sdk::PromptValues& values);
  };
  QuotedMessage system_text_, identity_text_, state_text_;
  std::string schema_text_;  // schema_json_ as dump() writes it
  Last last_;

  std::uint64_t llm_polls_{0};
  std::uint64_t fallthroughs_{0};
  /** Fall-throughs per reason: transport, timeout, http_status,
   *  malformed_json, schema, out_of_range, too_large (that order). */
  std::array<std::uint64_t, 7> by_reason_{};
  std::uint64_t guard_overrides_{0};
};

}  // namespace arcmas::plugins
