// What one run will cost, worked out before its first sample: the samples
// it takes, the LLM calls its agents, controller and supervisor make, and
// the bytes it writes, from the scenario's duration and periods, each
// element's period, the prompt templates each LLM caller names and the
// outputs (level, codec, cassette format). The bytes a line of each file,
// and what each codec makes of it, are calibrated on real runs, to within
// 25 % of what each of them wrote (run_budget.cpp).
// A campaign or a compare adds the runs' estimates up (campaign/plan_budget.hpp).
#pragma once

#include <string>
#include <vector>

#include "config/document.hpp"
#include "config/limits.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

class RunBudget {
 public:
  /** The estimate of the run @p a assembles from @p doc. With
   *  @p scenario_only (a scenario checked alone) the agents are unknown:
   *  the samples and the trajectory only, a lower bound. */
  RunBudget(const Document& doc, const Assembly& a, bool scenario_only = false);

  const Budget& estimate() const { return total_; }

  /** ConfigError, located at the key that drives it (the duration, the
   *  sample period, an agent's period...), when a figure of the estimate
   *  exceeds @p limit; bytes first, then LLM calls, then samples. */
  void check(const Document& doc, const Budget& limit) const;

  /** "37000 samples, 7404 LLM calls, about 58 MB" */
  std::string summary() const;

  /** One file, or the agents' logs together, and its share. */
  struct Part {
    std::string file;
    double lines{0};
    double bytes{0};
    std::string key;  // the key whose value drives its size
  };
  const std::vector<Part>& parts() const { return parts_; }

 private:
  Budget total_;
  std::vector<Part> parts_;
  std::string samples_key_, samples_why_;
  std::string llm_key_, llm_why_;
};

}  // namespace arcmas
