// What `arcmas run` and `arcmas validate` do, as functions the CLI and the
// tests share: build the run document from a scenario, an architecture and
// overrides; validate it; run it into a run directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/run_status.hpp"
#include "config/document.hpp"
#include "config/limits.hpp"
#include "config/schema_dir.hpp"
#include "llm/llm_router.hpp"

namespace arcmas {

class ResumeGate;

/** scenario + architecture (+ --set overrides, + --seed), merged,
 *  validated against run.schema.json and completed with that schema's
 *  defaults. ConfigError on any problem. */
Document build_run_document(const std::filesystem::path& scenario,
                            const std::filesystem::path& architecture,
                            const std::vector<std::string>& overrides,
                            std::optional<std::uint64_t> seed);

struct RunRequest {
  std::filesystem::path scenario;
  std::filesystem::path architecture;
  std::vector<std::string> overrides;
  std::optional<std::uint64_t> seed;
  std::optional<std::filesystem::path> out;  // default runs/<scenario>-<architecture>-<seed>
  bool force{false};
  bool progress{false};  // log progress during long runs (at info level, see output/log.hpp)
};

struct RunOutcome {
  RunStatus status{RunStatus::complete};
  std::filesystem::path dir;
  nlohmann::json metrics;
  std::string error;
};

/** Run one experiment. Never throws for bad input or a failed run: the
 *  outcome says what happened. */
RunOutcome run_experiment(const RunRequest& request);

/** Run @p prepare, the checks a command makes before its first run. What
 *  it throws is returned as the bad-input line: a ConfigError as it is
 *  (already located), anything else prefixed with @p source. */
std::optional<std::string> bad_input_of(const std::filesystem::path& source, const std::function<void()>& prepare);

/** How run_document() runs an already merged and validated document: where
 *  to, and what its manifest says beyond what the run itself knows. */
struct DocumentRun {
  std::optional<std::filesystem::path> out;  // default runs/<scenario>-<architecture>-<seed>
  bool force{false};
  bool progress{false};
  std::vector<std::string> overrides;                        // recorded in the manifest
  std::vector<std::filesystem::path> input_files;            // hashed into the manifest; --force never removes them
  nlohmann::json manifest_config;                            // "config" of the manifest; null: the document run
  nlohmann::json manifest_extra = nlohmann::json::object();  // further top-level manifest keys
  /** Called with the plugin list before the run directory is created; a
   *  ConfigError thrown here ends the run as bad input. */
  std::function<void(const nlohmann::json& plugins)> check_plugins;
  /** Resuming the killed run in `out` (see resume.hpp): its directory is
   *  reopened through this gate, and its manifest (resume_manifest, with
   *  manifest_extra) is kept, not replaced. */
  ResumeGate* resume{nullptr};
  nlohmann::json resume_manifest;
  /** Replaying (see replay.hpp): every LLM call answered from a cassette. */
  std::optional<LlmReplay> llm_replay;
};

/** Run @p doc (the output of build_run_document, or a manifest's "config")
 *  into a run directory; run_experiment() is this after merging the files. */
RunOutcome run_document(Document doc, const DocumentRun& spec);

/** @p name, the value at @p pointer of @p doc (the scenario's or the
 *  architecture's name), checked for use in the name of a default output
 *  directory (@p form, e.g. "runs/<scenario>-<architecture>-<seed>"): a
 *  ConfigError located at that key when it holds a '/', which would put the
 *  directory somewhere else than in runs/. */
void check_default_dir_name(const Document& doc, const std::string& pointer, const std::string& name,
                            const std::string& form);

/** Check one YAML file (scenario, architecture or merged run document),
 *  with @p overrides and @p seed applied as `run` applies them, against its
 *  schema and, where it names plugins, their parameter schemas.
 *  ConfigError on the first problem. */
void validate_file(const std::filesystem::path& file, const std::vector<std::string>& overrides = {},
                   std::optional<std::uint64_t> seed = std::nullopt);

/** Every check `run` makes before the first sample of @p scenario with
 *  @p architecture (with @p overrides and @p seed): the merged document, the
 *  plugins' parameter schemas, their create(), cross-references, the run's
 *  limits (run/run_budget.hpp). ConfigError on the first problem. Returns
 *  what the run's manifest would say of it: {"config": the merged document,
 *  "plugins": the plugin list}; @p estimate, if given, receives the run's
 *  estimated samples, LLM calls and bytes. */
nlohmann::json validate_run(const std::filesystem::path& scenario, const std::filesystem::path& architecture,
                            const std::vector<std::string>& overrides = {},
                            std::optional<std::uint64_t> seed = std::nullopt, Budget* estimate = nullptr);

}  // namespace arcmas
