/**
 * @file selector_network.hpp
 * @brief The YAML-declared selector network shared by the orchestrators
 *        (selector_chain, smart_chain): its parsing, its evaluation and its
 *        description.
 *
 * Per MV, an ordered chain of stages. The running value starts at an "init"
 * (a signal or a constant) or at one agent's proposal ("direct"); "min"/"max"
 * stages replace it with a candidate proposal only when that one is strictly
 * smaller/larger (so on a tie the earlier element keeps it). "clip" and
 * "rate_limit" are conditioning stages: the winner of an MV is the element
 * whose request reaches it (an agent or the init), and a conditioning stage
 * that changes the value is reported beside it.
 *
 * An orchestrator may replace the choice made at MIN/MAX stages through a
 * StageRule; the order of the stages, and so the priority of the agents, is
 * fixed by the parameters and cannot be changed by a rule.
 */
#pragma once

#include <string>
#include <vector>

#include "arcmas/toolkit/move_limit.hpp"
#include "arcmas/plugin.hpp"

namespace arcmas::plugins {

class SelectorNetwork {
 public:
  enum class Kind { Init,
                    Direct,
                    Min,
                    Max,
                    Clip,
                    RateLimit };
  struct Candidate {
    std::size_t source;  ///< signal index (Init) or agent/proposal index
    int element;         ///< index into elements()
  };
  struct Stage {
    Kind kind;
    std::vector<Candidate> candidates;  ///< one for Init and Direct; none for Clip
    bool constant_init{false};          ///< Init from a constant rather than a signal
    double constant{0.0};
    double lo{0.0}, hi{0.0};    ///< Clip
    sdk::MoveLimit move_limit;  ///< RateLimit
  };
  /** The value passed on by a stage and the element that set it. */
  struct Selection {
    double u;
    int element;
  };
  /** The choice at a MIN/MAX stage. The network calls it with the stage's
   *  input; the rule returns the stage's output. */
  class StageRule {
   public:
    virtual ~StageRule() = default;
    virtual Selection select(std::size_t mv, std::size_t stage, const Stage& s, Selection in,
                             const double* proposals) = 0;
  };

  /** Parse @p params' "mvs" against the agents and signals of @p context.
   *  @p plugin names the orchestrator in warnings. Throws sdk::ParamError. */
  SelectorNetwork(const sdk::Params& params, const sdk::Context& context, sdk::Host& host,
                  const std::string& plugin);

  /** The plain selection: the strictly most extreme candidate beyond the
   *  input (the first one on a tie), else the input. */
  static Selection plain(const Stage& s, Selection in, const double* proposals);

  /** {"elements", "conditioning", "network"}; see the ABI and the README. */
  nlohmann::json describe() const;
  /** Evaluate every MV's chain: @p proposals one per agent, @p signals as in
   *  the arbitration input. @p rule (null: plain()) chooses at MIN/MAX
   *  stages. Checks the sizes of @p in and @p out. */
  void evaluate(const sdk::ArbitrationInput& in, const double* proposals, sdk::ArbitrationOutput& out,
                StageRule* rule = nullptr);
  /** Per MV, the element that last changed the value after each stage, of
   *  the last evaluation. */
  nlohmann::json record() const;
  /** record().dump(), appended to @p out without building the document. */
  void write_record(std::string& out) const;

  const std::vector<std::string>& elements() const { return elements_; }
  const std::vector<std::string>& agents() const { return agents_; }
  const std::vector<std::string>& agent_mvs() const { return agent_mvs_; }
  std::size_t n_mv() const { return networks_.size(); }
  const std::string& mv_name(std::size_t m) const { return networks_[m].mv; }
  const std::vector<Stage>& stages(std::size_t m) const { return networks_[m].stages; }
  /** The stage winners of the last evaluation (-1 before the first). */
  const std::vector<int>& winners(std::size_t m) const { return networks_[m].winners; }
  /** The running value after each stage, of the last evaluation. */
  const std::vector<double>& values(std::size_t m) const { return networks_[m].values; }
  static const char* kind_name(Kind k);
  /** "a, b, c": names as error messages list them. */
  static std::string join(const std::vector<std::string>& names);

 private:
  struct Network {
    std::string mv;
    std::vector<Stage> stages;
    std::vector<int> winners;    // after each stage, of the last arbitration
    std::vector<double> values;  // the running value after each stage, likewise
    double last{0.0};            // the MV set at the last arbitration (for rate_limit)
  };

  int element(const std::string& name);
  Stage parse_stage(const sdk::Params& stage, const std::string& key, const std::string& mv,
                    const sdk::Context& ctx, bool first);

  std::string plugin_;
  std::vector<std::string> agents_;     // declaration order = proposal order
  std::vector<std::string> agent_mvs_;  // the MV each agent drives
  std::vector<std::string> elements_;
  std::vector<Network> networks_;  // in the plant's MV order
  // For write_record: the networks in dump()'s key order, and every MV and
  // element name quoted once as JSON text.
  std::vector<std::size_t> record_order_;
  std::vector<std::string> quoted_mvs_, quoted_elements_;
  bool uses_clip_{false};
  int clip_element_{-1};
  bool uses_rate_limit_{false};
  int rate_limit_element_{-1};
};

}  // namespace arcmas::plugins
