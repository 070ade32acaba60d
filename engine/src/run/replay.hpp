// `arcmas replay RUN_DIR`: the run again from its directory alone (the
// manifest's resolved document and embedded prompt templates), every LLM
// call answered by the `replay` backend from the run's llm/calls.jsonl,
// and its outputs compared with the run's (see output_compare.hpp).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "run/experiment.hpp"
#include "output/output_compare.hpp"

namespace arcmas {

struct ReplayRequest {
  std::filesystem::path run_dir;
  std::optional<std::filesystem::path> out;  // default: <run_dir>-replay, replaced if it is a run directory
  bool strict{false};                        // a plugin whose file hash changed is an error, not a warning
  bool force{false};                         // an existing run directory at out is replaced
};

struct ReplayOutcome {
  RunStatus status{RunStatus::complete};  // of the re-run itself
  std::filesystem::path dir;
  std::vector<std::string> warnings;           // plugins whose hash changed
  std::optional<OutputDifference> difference;  // the first; for a replay that failed, within what it wrote
  std::string error;
  bool reproduced() const { return status == RunStatus::complete && !difference; }
};

ReplayOutcome replay_run(const ReplayRequest& request);

}  // namespace arcmas
