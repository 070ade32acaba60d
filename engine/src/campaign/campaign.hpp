// A campaign file (schemas/campaign.schema.json) and the plan it expands
// to: every scenario with every architecture, at every grid point, for
// every seed, minus the excluded combinations. The plan's order is fixed
// (scenario, architecture, grid point, seed, each as listed; grid axes in
// the name order of their keys), and each run has a stable id: a short
// hash of its resolved inputs, which names its run directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/limits.hpp"

namespace arcmas {

/** Seed i (from 0) of a campaign with {count, campaign_seed: S}: the
 *  (i+1)-th output of SplitMix64 started at state S, shifted right by one
 *  bit so that it is a non-negative 63-bit integer, as run seeds are. */
std::uint64_t derived_seed(std::uint64_t campaign_seed, std::uint64_t index);

/** One point on one grid axis. */
struct GridPoint {
  std::string label;                   // what runs.csv and the summary show
  std::vector<std::string> overrides;  // key=value, applied in order
};

struct GridAxis {
  std::string name;
  std::vector<GridPoint> points;
};

struct PlannedRun {
  std::string id;        // 12 hex digits of the SHA-256 of the resolved inputs
  std::size_t index{0};  // the run's place in the plan, from 0
  std::string scenario;  // as the campaign file lists it
  std::string architecture;
  std::filesystem::path scenario_file;  // resolved against the campaign file's folder
  std::filesystem::path architecture_file;
  std::string scenario_sha256;
  std::string architecture_sha256;
  std::map<std::string, std::string> grid;  // axis -> point label
  std::vector<std::string> overrides;       // the campaign's set:, then the grid points', axis by axis
  std::uint64_t seed{0};
  std::size_t point{0};  // which (scenario, architecture, grid point) combination, from 0
  Budget estimate;       // its samples, LLM calls and bytes; filled by checked_campaign (sweep.hpp)
};

struct Campaign {
  std::filesystem::path file;
  std::string name;
  std::vector<std::string> scenarios;
  std::vector<std::string> architectures;
  std::vector<std::uint64_t> seeds;
  nlohmann::json seed_rule;  // how the seeds were chosen, for campaign.json
  std::vector<std::string> common_overrides;
  std::vector<GridAxis> axes;
  std::vector<std::vector<std::string>> zip;
  std::vector<std::string> report;
  std::vector<std::string> figures;
  Limits limits;                 // its `limits` (plan_* only; the runs' own are their documents')
  std::vector<PlannedRun> runs;  // the plan
};

/** Read, validate and expand a campaign file. ConfigError, located as
 *  "file:line:col: key: message", on any problem: the schema, a missing
 *  scenario or architecture file, a zip group naming an unknown axis or
 *  axes of different lengths, an exclude entry naming an unknown key or a
 *  value that no run has, two runs with the same inputs, an empty plan. */
Campaign load_campaign(const std::filesystem::path& file);

/** The plan as campaign.json records it. */
nlohmann::json plan_json(const Campaign& c);

/** The runs of slice @p k (from 1) of @p n: those whose plan index i has
 *  i mod n = k - 1. The n slices are disjoint and cover the plan. */
std::vector<PlannedRun> shard(const std::vector<PlannedRun>& runs, std::size_t k, std::size_t n);

/** "K/N" with 1 <= K <= N; ConfigError "--shard 'text': ..." otherwise. */
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text);

}  // namespace arcmas
