/**
 * @file llm_monolith.hpp
 * @brief The "llm_monolith" controller: one LLM sets every MV (the monolith
 *        ablation, Architecture D). No agents, no selector chain: the
 *        priority among the constraints is only written in its prompt.
 *
 * It steps at its period (normally every sample) and asks its backend every
 * llm_period, starting at t = 0. One request carries, rendered by two
 * prompt templates, every measured CV, every constraint with its rank, its
 * bound now, the MVs that help and in which direction, each MV's default
 * now, its previous command and the last `history` calls. It never sees a
 * disturbance. The answer is one whole percent of each MV's range per MV
 * plus a rationale, under a schema generated from the MV names; between
 * calls it holds its command, and the host's conditioning (clip,
 * rate_limit) acts on that command at every step.
 *
 * Anything but a valid answer (transport error, timeout, an answer past the
 * deadline, unparsable or ill-typed text, a value outside 0..100) holds the
 * previous command. Each is counted by reason, and every call gets a line in
 * controller.jsonl. The request also carries its content as data
 * ("context", kind "monolith"), which the emulated stand-in reads instead
 * of the text.
 */
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "arcmas/toolkit/llm_failure.hpp"
#include "arcmas/plugin.hpp"
#include "arcmas/toolkit/prompt_template.hpp"
#include "arcmas/toolkit/signal_value.hpp"

namespace arcmas::plugins {

class LlmMonolith : public sdk::Controller {
 public:
  /** An MV as the monolith knows it. */
  struct Mv {
    std::string name, label, unit, effect;
    double lo{0}, hi{100};
    sdk::SignalValue default_value;
    /** A value as a percent of the range, and back. */
    double percent(double value) const { return 100.0 * (value - lo) / (hi - lo); }
    double value(double percent) const { return lo + percent * (hi - lo) / 100.0; }
  };
  /** A measured CV as it is shown. */
  struct Cv {
    std::string name, label, unit;
    std::string format{"{:.4g}"};  // "{:SPEC}": the plant's format, or ".Nf" from decimals
    std::size_t signal{0};
  };
  struct Constraint {
    std::string name, label, note;
    int rank{1};
    std::size_t cv{0};  // index into the CVs
    bool upper{true};   // cv <= bound; else cv >= bound
    sdk::SignalValue bound;
    double band{1};
    std::vector<std::pair<std::size_t, bool>> helps;  // (MV index, true: raise)
  };

  LlmMonolith(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  void step(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override;
  nlohmann::json record() const override;
  nlohmann::json counters() const override;
  bool log_step() const override { return called_; }

  /** The placeholders of the system template, and of the state template
   *  (which may use the system's too). */
  static const sdk::PromptFields& system_fields();
  static const sdk::PromptFields& state_fields();
  /** The answer schema: one integer 0..100 per MV name, and a rationale. */
  static nlohmann::json answer_schema(const std::vector<std::string>& mv_names, std::int64_t rationale_max);

  const std::vector<double>& command() const { return command_; }

 private:
  void call(const sdk::ArbitrationInput& in);
  /** The commands read from @p text (percent per MV), or empty with
   *  @p reason and @p why set. */
  std::optional<std::vector<double>> read_answer(const std::string& text, sdk::llm::Reason& reason,
                                                 std::string& why, std::string& rationale) const;
  std::string bound_text(const Constraint& c, const double* signals) const;
  std::string format_cv(const Cv& cv, double v) const;
  std::string commands_text(const std::vector<double>& command) const;

  sdk::Host host_;
  std::string name_, backend_;
  SimTime llm_period_{0};
  std::size_t history_size_{3};
  std::int64_t rationale_max_{240}, max_tokens_{300};
  std::vector<Mv> mvs_;                  // in the plant's input order
  std::vector<Cv> cvs_;                  // the measured CVs, in signal order
  std::vector<Constraint> constraints_;  // by rank
  nlohmann::json schema_;
  std::string system_text_;
  sdk::PromptTemplate state_;
  sdk::PromptValues values_{state_fields()};

  std::vector<double> command_;  // held between calls
  bool answered_{false};         // a valid answer has set the command
  bool called_{false};           // the last step asked the backend

  struct Past {
    SimTime t{0};
    std::vector<double> y, command;
  };
  std::deque<Past> history_;

  struct Last {
    SimTime t{0};
    std::string state, answer, rationale, request_hash, error, fallback_reason;
    std::vector<double> percent;
    double latency_s{0};
    std::uint32_t attempts{0};
  } last_;
  std::uint64_t calls_{0}, fallthroughs_{0}, schema_failures_{0};
  std::array<std::uint64_t, sdk::llm::kReasons.size()> by_reason_{};
};

}  // namespace arcmas::plugins
