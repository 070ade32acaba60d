// `arcmas diff RUN_A RUN_B`: where two runs part. The inputs (the resolved
// documents of their manifests, as a JSON patch), the first sample where a
// trajectory signal differs by more than a tolerance, the agents whose
// mode, proposal or rationale first differ at or before that time, and the
// metrics side by side.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

struct RunDiffRequest {
  std::filesystem::path a, b;
  std::vector<std::string> signals;  // trajectory columns to compare; empty: every column both runs have
  double tol{0.0};                   // |a - b| above this is a difference; text columns must be equal
};

struct AgentDivergence {
  std::string agent;
  double t{0};
  std::vector<std::string> fields;  // "mode", "proposal", "rationale" (or "record" for anything else)
  nlohmann::json a, b;              // the two records' values of the first field
};

struct RunDiff {
  nlohmann::json config_patch = nlohmann::json::array();  // RFC 6902 from A's document to B's
  std::optional<double> diverge_t;                        // first sample beyond tol
  std::vector<std::string> diverge_signals;               // at that sample, in column order
  std::vector<std::pair<double, double>> diverge_values;  // A's and B's values of those signals
  std::string trajectory_note;                            // e.g. one run is longer
  std::vector<AgentDivergence> agents;                    // first differences, at or before diverge_t
  nlohmann::json metrics = nlohmann::json::object();      // name: {a, b, diff}
  bool metrics_differ{false};
  bool identical() const {
    return config_patch.empty() && !diverge_t && trajectory_note.empty() && agents.empty() && !metrics_differ;
  }
  nlohmann::json to_json() const;
  std::string to_text(const std::string& name_a, const std::string& name_b) const;
};

/** ConfigError (one line naming the file) for a directory that is not a
 *  readable run, or a --signals name that is not a trajectory column. */
RunDiff diff_runs(const RunDiffRequest& request);

}  // namespace arcmas
