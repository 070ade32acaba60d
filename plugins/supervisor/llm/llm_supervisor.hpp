/**
 * @file llm_supervisor.hpp
 * @brief The "llm_supervisor": at every tick it renders two prompt
 *        templates (a static system message, rendered once, and the state
 *        of this tick), asks the named backend for
 *        {<regime_field>, <one integer per tunable>, rationale}, and turns a
 *        valid answer into parameters for the orchestrator.
 *
 * The answer's schema is generated from the orchestrator's tunables (each
 * an integer within its bounds) and the declared regimes (an enum), so a
 * server that enforces a grammar can only produce well-typed answers. The
 * request also carries the snapshot and the classification as data
 * ("context"), which the emulated stand-in reads instead of the text.
 * Anything but a valid answer (transport error, timeout, unparsable or
 * ill-typed text) keeps the parameters in force: a fall-through, logged.
 * The values' bounds are checked by the orchestrator, not here.
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/plugin.hpp"
#include "arcmas/toolkit/prompt_template.hpp"
#include "arcmas/toolkit/regime_rules.hpp"

namespace arcmas::plugins {

class LlmSupervisor : public sdk::Supervisor {
 public:
  LlmSupervisor(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  nlohmann::json tick(SimTime t_us, const nlohmann::json& snapshot) override;
  nlohmann::json record() const override;
  nlohmann::json counters() const override;

  /** The placeholders of the system template, and of the state template
   *  (which may use the system's too). */
  static const sdk::PromptFields& system_fields();
  static const sdk::PromptFields& state_fields();
  /** The answer schema for @p tunables and @p regimes. */
  static nlohmann::json answer_schema(const std::vector<sdk::Context::Tunable>& tunables,
                                      const std::vector<std::string>& regimes, const std::string& regime_field,
                                      std::int64_t rationale_max);

 private:
  /** The answer read from @p text, or empty with @p why set. */
  std::optional<nlohmann::json> read_answer(const std::string& text, std::string& why) const;
  std::string chain_text(const sdk::Context& context) const;

  sdk::Host host_;
  std::string backend_;
  std::string regime_field_;
  std::int64_t rationale_max_{240};
  std::int64_t max_tokens_{300};
  std::vector<sdk::Context::Tunable> tunables_;
  sdk::RegimeRules rules_;
  nlohmann::json schema_;
  std::string system_text_;
  sdk::PromptTemplate state_;
  sdk::PromptValues values_{state_fields()};

  struct Last {
    std::string request_hash, error, fallback_reason;
    double latency_s{0};
    std::uint32_t attempts{0};
  } last_;
  std::uint64_t calls_{0}, invalid_{0}, failed_{0};
};

}  // namespace arcmas::plugins
