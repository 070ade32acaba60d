#include "run/replay.hpp"

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "codec/output_file.hpp"
#include "base/errors.hpp"
#include "output/log.hpp"
#include "output/output_compare.hpp"
#include "run/recorded_run.hpp"

namespace arcmas {

namespace fs = std::filesystem;

ReplayOutcome replay_run(const ReplayRequest& req) {
  ReplayOutcome outcome;
  ScratchDir prompts("replay-prompts");
  RecordedRun rec;
  try {
    rec = read_recorded_run(req.run_dir, prompts.path());
    // A damaged file is refused before the replay runs; one that stops
    // short (a killed or failed run) is compared as far as it goes, and said.
    const bool complete = rec.manifest.value("status", std::string()) == "complete";
    for (const auto& cut : check_outputs_readable(req.run_dir, complete))
      host_logger().warn("{} (the run is '{}'): compared up to its last whole line", cut,
                         rec.manifest.value("status", std::string()));
  } catch (const std::exception& e) {
    outcome.status = RunStatus::bad_input;
    outcome.error = e.what();
    return outcome;
  }
  const fs::path found = find_output(req.run_dir / "llm", "calls.jsonl");
  const fs::path cassette = found.empty() ? req.run_dir / "llm" / "calls.jsonl" : found;
  const bool uses_llm = rec.doc.json.contains("llm_backends") && rec.doc.json["llm_backends"].is_object() &&
                        !rec.doc.json["llm_backends"].empty();
  if (uses_llm && !fs::exists(cassette)) {
    outcome.status = RunStatus::bad_input;
    outcome.error = fmt::format("{}: cannot open file: the run declares LLM backends but recorded no calls",
                                cassette.string());
    return outcome;
  }

  DocumentRun spec;
  std::string base = req.run_dir.filename().string();
  if (base.empty() || base == ".") base = fs::absolute(req.run_dir).lexically_normal().parent_path().filename().string();
  spec.out = req.out ? *req.out : req.run_dir.parent_path() / (base + "-replay");
  spec.force = !req.out || req.force;  // the default folder is the replay's own
  spec.overrides = rec.overrides;
  spec.manifest_config = rec.config;
  spec.manifest_extra = {{"replay_of", fs::absolute(req.run_dir).lexically_normal().string()}};
  // The router answers every LLM call from the run's own cassette.
  if (uses_llm) spec.llm_replay = LlmReplay{cassette, rec.manifest.value("plugins", nlohmann::json::array())};
  spec.check_plugins = [&](const nlohmann::json& plugins) {
    outcome.warnings = changed_plugins(rec.manifest.value("plugins", nlohmann::json::array()), plugins, true);
    if (req.strict && !outcome.warnings.empty())
      throw ConfigError(fmt::format("{}: plugins: {} (--strict)", (req.run_dir / "manifest.json").string(),
                                    outcome.warnings.front()));
    for (const auto& w : outcome.warnings) host_logger().warn("{}", w);
  };
  const RunOutcome run = run_document(std::move(rec.doc), spec);
  outcome.status = run.status;
  outcome.dir = run.dir;
  outcome.error = run.error;
  if (run.status != RunStatus::bad_input && !run.dir.empty()) {
    try {
      outcome.difference = first_output_difference(req.run_dir, run.dir, run.status != RunStatus::complete);
    } catch (const std::exception& e) {
      outcome.status = RunStatus::failed;
      outcome.error = e.what();
    }
  }
  return outcome;
}

}  // namespace arcmas
