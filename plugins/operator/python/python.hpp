/**
 * @file python.hpp
 * @brief The "python" operator: an operator agent written in Python.
 *
 * At creation the plugin imports the agent's module (looked for in `path`,
 * relative to the file that declares the agent) and makes one object of
 * its class, `cls(options, host)`. Per poll:
 *  - the rule quantities are computed by rule_law.hpp and the poll's values
 *    by poll_context.hpp, exactly as the llm operator does for its prompt;
 *  - those values go, as a dict, to the object's propose(context), with
 *    the interpreter lock taken around the call;
 *  - a valid answer {"u": number, "mode": IDLE|ACTIVE|SATURATED,
 *    "rationale": text} is shaped as a native agent's request is (the
 *    Lever-B term when on, clip, slew, clip) and, for a safety override
 *    with its guard on, replaced by the rule value;
 *  - an exception, or an answer that is not such a request, falls through
 *    to the rule proposal, counted under its reason (import, exception,
 *    not_a_mapping, missing_key, wrong_type, not_finite, unknown_mode) and
 *    logged. A module whose own code fails while it is imported (a missing
 *    dependency, say) falls through at every poll with reason import.
 * The agent may call host.call_llm(backend, request) to reach the run's
 * LLM backends, through the host, so that its calls are in the cassette
 * and replay like an llm agent's. No wall-clock limit applies unless
 * max_wall_s is given; then one call taking longer fails the run.
 */
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "arcmas/plugin.hpp"
#include "poll_context.hpp"
#include "rule_law.hpp"

namespace arcmas::plugins {

class PythonOperator : public sdk::Operator {
 public:
  PythonOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  ~PythonOperator() override;
  PythonOperator(const PythonOperator&) = delete;
  PythonOperator& operator=(const PythonOperator&) = delete;

  nlohmann::json describe() const override;
  sdk::Proposal propose(const sdk::Observation& obs) override;
  void applied(SimTime t_us, double u_applied) override;
  nlohmann::json record() const override;
  nlohmann::json counters() const override;

  /** The fall-through reasons, in the order of the counters. */
  static constexpr std::array<const char*, 7> kReasons = {
      "import", "exception", "not_a_mapping", "missing_key", "wrong_type", "not_finite", "unknown_mode"};

  const rule::Law& law() const { return law_; }
  const rule::Identity& identity() const { return id_; }
  /** The wall time the interpreter's start took when this agent started
   *  it (0 otherwise), for benchmarks: it is reported apart from the polls. */
  double interpreter_start_s() const { return interpreter_start_s_; }

  /** What the object's answer said, once checked. */
  struct Answer {
    double u{0.0};
    int mode{-1};
    std::string rationale;
  };

 private:
  struct Python;  // the interpreter's objects, behind the lock

  /** What the last poll did, for record(). */
  struct Last {
    double t{0.0};
    rule::Step step;
    std::optional<Answer> answer;
    std::optional<double> u_answered;  // the answer after Lever B, clip, slew, clip
    double u_request{0.0};
    bool fallback{false};
    std::optional<std::size_t> reason;
    std::string error;
    bool guard_applied{false};
    std::uint64_t llm_calls{0};
  };

  /** Import the module and make the agent's object (the lock held). */
  void load(const sdk::Params& params, const std::filesystem::path& dir);
  /** Call propose() and check its answer; on failure set @p reason and @p detail. */
  std::optional<Answer> ask(std::size_t& reason, std::string& detail, std::uint64_t& llm_calls);

  rule::Identity id_;
  rule::Law law_;
  sdk::Host host_;
  rule::PollContext poll_;
  std::string module_, class_;
  bool safety_override_{false};
  bool guard_{true};
  bool concurrent_{false};
  std::optional<double> max_wall_s_;
  double interpreter_start_s_{0.0};
  std::unique_ptr<Python> py_;
  Last last_;

  std::uint64_t polls_{0};
  std::uint64_t fallthroughs_{0};
  std::array<std::uint64_t, kReasons.size()> by_reason_{};
  std::uint64_t guard_overrides_{0};
  std::uint64_t llm_calls_{0};
};

}  // namespace arcmas::plugins
