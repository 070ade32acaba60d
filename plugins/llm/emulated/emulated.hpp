/**
 * @file emulated.hpp
 * @brief The "emulated" LLM backend: an offline, deterministic STAND-IN for
 *        a local model. It runs no model; it reads the rule's recommendation
 *        from the request's structured "context" (never from the rendered
 *        prompt text, so the wording of a template cannot change what it
 *        answers) and answers with it, and can inject reproducible faults.
 *        A supervisor's request (supervisor_answer.hpp) and a monolithic
 *        controller's (monolith_answer.hpp) get answers of their own rules.
 *        Every rationale it writes starts "[emulated] ".
 *        Asked for a continuous target (Lever C: "continuous_target" true in
 *        the context), it adds "u_target": the point its own answer names
 *        on the axis from u_idle to u_saturate, at the rule's exact linear
 *        alpha instead of the whole percent (the midpoint when it answers
 *        the oscillation flag with ACTIVE 50, the ends for IDLE and
 *        SATURATED, which alpha reaches there anyway).
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "arcmas/plugin.hpp"

namespace arcmas::plugins {

class EmulatedBackend : public sdk::LlmBackend {
 public:
  /** What the stand-in read from the request's "context" object. */
  struct Reading {
    std::optional<std::string> mode;  ///< "recommended_mode": IDLE, ACTIVE or SATURATED
    std::optional<double> alpha;      ///< "alpha": the rule's linear intensity
    std::optional<bool> oscillating;  ///< "oscillating": true or false
    // Lever C: read only when "continuous_target" is true.
    bool continuous_target{false};
    std::optional<double> u_idle, u_saturate;
  };
  enum class Fault { none,
                     timeout,
                     malformed,
                     schema,
                     wrong_mode };

  EmulatedBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  /** Thread-safe: a pure function of the request and the configuration. */
  Reply complete(const std::string& request_json) override;

  /** Read the values out of a request's "context"; a value that is
   *  missing or of the wrong type stays empty. */
  static Reading read_context(const nlohmann::json& request);
  /** The fault-free answer for @p reading (a JSON object as text). */
  static std::string answer_text(const Reading& reading);

  /** The uniform [0, 1) draw for the canonical hash @p hash_hex of a request's context. */
  double draw(const std::string& hash_hex) const;
  /** Which fault, if any, the request whose context hashes to @p hash_hex gets. */
  Fault fault_for(const std::string& hash_hex) const;

 private:
  std::uint64_t seed_{0};
  double timeout_{0}, malformed_{0}, schema_{0}, wrong_mode_{0};
  double latency_s_{0};
};

}  // namespace arcmas::plugins
