/**
 * @file selector_chain.hpp
 * @brief An orchestrator that runs, per MV, an ordered chain of override
 *        selectors declared in its params.
 *
 * Each MV's running value starts at an "init" (a signal or a constant) or at
 * one agent's proposal ("direct"); "min"/"max" stages replace it with a
 * candidate proposal only when that one is strictly smaller/larger (so on a
 * tie the earlier element keeps it). "clip" and "rate_limit" are
 * conditioning stages: the winner of an MV is the element whose request
 * reaches it (an agent or the init), and a conditioning stage that changes
 * the value is reported beside it (ArbitrationOutput::conditioned).
 * record() keeps, per stage, the element that last changed the value.
 */
#pragma once

#include <string>
#include <vector>

#include "arcmas/sdk/plugin.hpp"

namespace arcmas::plugins {

class SelectorChain : public sdk::Orchestrator {
 public:
  SelectorChain(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  nlohmann::json describe() const override;
  void arbitrate(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) override;
  nlohmann::json record() const override;

  const std::vector<std::string>& elements() const { return elements_; }

 private:
  enum class Kind { Init, Direct, Min, Max, Clip, RateLimit };
  struct Candidate {
    std::size_t source;  // signal index (Init) or agent/proposal index
    int element;         // index into elements_
  };
  struct Stage {
    Kind kind;
    std::vector<Candidate> candidates;  // one for Init and Direct; none for Clip
    bool constant_init{false};          // Init from a constant rather than a signal
    double constant{0.0};
    double lo{0.0}, hi{0.0};            // Clip
    double max_move{0.0};               // RateLimit: largest change per arbitration [%]
  };
  struct Network {
    std::string mv;
    std::vector<Stage> stages;
    std::vector<int> winners;  // after each stage, of the last arbitration
    double last{0.0};          // the MV set at the last arbitration (for rate_limit)
  };

  int element(const std::string& name);
  Stage parse_stage(const sdk::Params& stage, const std::string& key, const std::string& mv,
                    const sdk::Context& ctx, bool first);

  std::vector<std::string> agents_;     // declaration order = proposal order
  std::vector<std::string> agent_mvs_;  // the MV each agent drives
  std::vector<std::string> elements_;
  std::vector<Network> networks_;       // in the plant's MV order
  bool uses_clip_{false};
  int clip_element_{-1};
  bool uses_rate_limit_{false};
  int rate_limit_element_{-1};
};

}  // namespace arcmas::plugins
