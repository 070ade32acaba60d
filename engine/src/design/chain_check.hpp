// The chain check: rules a selector chain must keep on its plant, each one
// function over the chain's facts (design/chain_facts.hpp) and, for the
// rules that need it, the plant's linear model at the operating point. The
// criteria, with their numbers, are in docs/design.md ("Check a chain").
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "config/document.hpp"
#include "design/chain_facts.hpp"

namespace arcmas::design {

enum class Severity { error,
                      warning,
                      note };

/** "error", "warning" or "note". */
const char* severity_name(Severity s);

struct Finding {
  Severity severity{Severity::note};
  std::string rule;     ///< the rule's id, e.g. "final-clip"
  std::string pointer;  ///< where in the architecture it is about
  std::string message;
};

/** What the model-based rules read: the steady-state gains and the time
 *  constants of the (MV, CV) pairs at the operating point. Filled from the
 *  linearisation once it exists; the check runs without it. */
struct ChainLinearModel {
  std::vector<std::string> mvs, cvs;
  std::vector<std::vector<double>> gain;   ///< [cv][mv]: G(0) [CV unit / MV unit]
  std::vector<std::vector<double>> tau_s;  ///< [cv][mv]: the pair's time constant [s]; NaN where it has none
  std::vector<double> cv_values;           ///< each CV at the point the model was taken at
  std::string point;                       ///< that point, in words, for the messages
};

/** One rule. A rule that needs the model and is given none is not run: the
 *  check reports it in a note ("needs the linear model: not checked").
 *  A model-based rule whose check is not written yet has no function. */
struct ChainRule {
  std::string_view id;
  std::string_view what;  ///< one line, for the note of a rule not checked
  bool needs_model{false};
  void (*check)(const ChainFacts&, const ChainLinearModel*, std::vector<Finding>&){nullptr};
};

/** Every rule, in the order the check runs them and prints their findings. */
const std::vector<ChainRule>& chain_rules();

/** Run every rule on @p facts; @p model may be null. An architecture with
 *  no network gets one note and no rule. */
std::vector<Finding> check_chain(const ChainFacts& facts, const ChainLinearModel* model = nullptr,
                                 const std::string& no_model_reason = "");

/** "file:line:col: severity: rule: message", located with @p map (the
 *  run document's source map); "file: ..." when the line is unknown. */
std::string finding_line(const SourceMap& map, const Finding& f);

}  // namespace arcmas::design
