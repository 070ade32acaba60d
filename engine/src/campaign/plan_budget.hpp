// What a plan of runs (a sweep's campaign, a compare's architectures and
// seeds) will cost: its runs' estimates (run/run_budget.hpp) added up,
// printed before the first run and held to the plan's limits.
#pragma once

#include <cstddef>
#include <string>

#include "config/document.hpp"
#include "config/limits.hpp"

namespace arcmas {

class PlanBudget {
 public:
  /** @p runs runs of estimate @p each. */
  void add(const Budget& each, std::size_t runs = 1);

  const Budget& estimate() const { return total_; }
  std::size_t runs() const { return runs_; }

  /** "144 runs: 5328000 samples, 715968 LLM calls, about 12 GB written" */
  std::string summary() const;

  /** ConfigError, located at @p pointer of @p doc (the campaign's limits,
   *  or where the plan is declared), when a figure exceeds @p limit; bytes
   *  first, then LLM calls, then samples. @p raise says how to raise it
   *  ("limits: {plan_bytes: ...} in the campaign"), with "{key}" and
   *  "{value}" for the limit's key and a value that would do. */
  void check(const Document& doc, const std::string& pointer, const Budget& limit, const std::string& raise) const;

 private:
  Budget total_;
  std::size_t runs_{0};
};

}  // namespace arcmas
