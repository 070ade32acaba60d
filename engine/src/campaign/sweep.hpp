// `arcmas sweep`: a campaign's plan run by the runner into one directory,
// DIR/campaign.json (the plan) and DIR/runs/<id> (one run directory each).
// A rerun skips what is complete; --shard runs one slice of the plan, so
// that a Slurm array (see slurm_script.hpp) or GNU parallel can split it.
#pragma once

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include "campaign/campaign.hpp"
#include "campaign/plan_budget.hpp"
#include "run/experiment.hpp"

namespace arcmas {

struct SweepRequest {
  std::filesystem::path campaign;
  std::filesystem::path out;
  unsigned jobs{0};                                          // 0 = the number of cores
  std::optional<std::pair<std::size_t, std::size_t>> shard;  // (K, N), K from 1
  std::filesystem::path executable;                          // the arcmas binary for the workers; default this process's
  std::FILE* progress{stderr};
};

struct SweepOutcome {
  RunStatus status{RunStatus::complete};  // failed if a run of the slice did not complete
  std::size_t planned{0};                 // runs in the whole plan
  std::size_t selected{0};                // runs in this slice
  std::size_t skipped{0};                 // complete before this sweep started
  std::size_t ran{0};
  std::size_t failed{0};
  std::string error;
};

/** The plan of @p campaign_file, checked: loads and expands the campaign
 *  and validates each (scenario, architecture, grid point) as `run` would
 *  (with its first seed), its limits included; @p combinations, if given,
 *  receives how many. Each run's `estimate` is filled in, and the plan's
 *  sum (plan_budget()) is held to the campaign's limits. ConfigError on
 *  bad input. Nothing is written. */
Campaign checked_campaign(const std::filesystem::path& campaign_file, std::size_t* combinations = nullptr);

/** What every run of @p runs (a checked plan, or a slice of one) will cost together. */
PlanBudget plan_budget(const std::vector<PlannedRun>& runs);

/** The plan of @p campaign_file, checked (checked_campaign) and recorded:
 *  writes DIR/campaign.json, or, when one is there, compares the plan with
 *  it. ConfigError on bad input or a differing plan (naming the first run
 *  id that differs). */
Campaign prepare_campaign(const std::filesystem::path& campaign_file, const std::filesystem::path& out);

/** Run the slice of the plan that is not complete yet. Never throws. */
SweepOutcome run_sweep(const SweepRequest& request);

}  // namespace arcmas
