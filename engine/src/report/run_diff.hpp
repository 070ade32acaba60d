// `arcmas diff RUN_A RUN_B`: where two runs part. The inputs (the resolved
// documents of their manifests, as a JSON patch), the first sample where a
// trajectory signal differs by more than a tolerance, the agents whose
// records (mode, proposal, rationale, or anything else) first differ at or
// before that time, the first difference of every other log (orchestrator,
// supervisor, controller, the LLM cassette; a log only one run has), and the
// metrics side by side. Logs are compared decoded: a compressed run and a
// plain one of the same inputs differ only in their resolved documents.
// With `all`, every trajectory column that diverges and every member of a
// log record that differs is listed at its first time, not only the first.
// A trajectory cell is a number when it reads as a finite one, else text
// (a winner's name, a conditioning stage): text compares and shows as text.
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
  bool all{false};                   // every diverging column and member at its first time, not only the first
};

/** Where one column (of the trajectory) or one member of a log's records
 *  (by its path, e.g. "mv.u1"; for an agent "mode", "proposal",
 *  "rationale" or the member's path) first differs. */
struct ColumnDivergence {
  std::string name;
  std::size_t line{0};       // the log's 1-based record; 0 for a trajectory column
  std::optional<double> t;   // the time of that row or record (A's, else B's), when it has one
  nlohmann::json a, b;       // the two values there: numbers, or text as strings
};

struct AgentDivergence {
  std::string agent;
  double t{0};
  std::vector<std::string> fields;  // "mode", "proposal", "rationale" (or "record" for anything else)
  nlohmann::json a, b;              // the two records' values of the first field
  std::vector<ColumnDivergence> columns;  // with all: every field that differs, at its first record
};

/** The first difference of a log (a .jsonl file) between the two runs. */
struct LogDivergence {
  std::string file;  // its name in the run directory, without a compression suffix
  std::size_t line{0};  // 1-based; 0 when the log is in one run only
  std::optional<double> t;  // the time of A's record there (else B's), when it has one
  std::string what;         // one sentence
  std::vector<ColumnDivergence> columns;  // with all: every member that differs, at its first record
};

struct RunDiff {
  bool all{false};  // the request's: the columns below are filled
  nlohmann::json config_patch = nlohmann::json::array();  // RFC 6902 from A's document to B's
  std::optional<double> diverge_t;                        // first sample beyond tol
  std::vector<std::string> diverge_signals;               // at that sample, in column order
  std::vector<std::pair<nlohmann::json, nlohmann::json>> diverge_values;  // A's and B's values there
  std::vector<ColumnDivergence> columns;  // with all: every diverging column at its first time, by time
  std::string trajectory_note;                            // e.g. one run is longer
  std::vector<AgentDivergence> agents;                    // first differences, at or before diverge_t (all: any)
  std::vector<LogDivergence> logs;                        // every other first difference of a log, by time
  std::vector<std::string> notes;                         // files that stop short, read as far as they go
  nlohmann::json metrics = nlohmann::json::object();      // name: {a, b, diff}
  bool metrics_differ{false};
  bool identical() const {
    return config_patch.empty() && !diverge_t && trajectory_note.empty() && agents.empty() && logs.empty() &&
           !metrics_differ;
  }
  nlohmann::json to_json() const;
  std::string to_text(const std::string& name_a, const std::string& name_b) const;
};

/** ConfigError (one line naming the file) for a directory that is not a
 *  readable run (a manifest its schema refuses, a damaged compressed file,
 *  a log line that is not a JSON object, a file of a complete run that
 *  stops short), or a --signals name that is not a trajectory column. */
RunDiff diff_runs(const RunDiffRequest& request);

}  // namespace arcmas
