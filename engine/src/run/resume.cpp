#include "run/resume.hpp"

#include <memory>
#include <optional>

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "base/errors.hpp"
#include "output/output_compare.hpp"
#include "output/log.hpp"
#include "output/resume_gate.hpp"
#include "output/run_lock.hpp"
#include "run/run_record.hpp"
#include "run/recorded_run.hpp"

namespace arcmas {

namespace fs = std::filesystem;

namespace {

/** check_json_lines() of every log of @p run_dir, as the gate holds it
 *  (its whole lines: a torn tail is cut). */
void check_log_lines(ResumeGate& gate, const fs::path& run_dir) {
  std::error_code ec;
  for (fs::recursive_directory_iterator it(run_dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file() && is_log(it->path().filename().string()))
      check_json_lines(it->path(), gate.open_file(it->path()).text);
}

}  // namespace

ResumeOutcome resume_run(const fs::path& run_dir, bool progress) {
  ResumeOutcome outcome;
  outcome.dir = run_dir;
  // One writer per run: taken before anything on disk is read, so that
  // what is read stays what is on disk until the resume ends, and held
  // to the end. A folder that is no run is left without a lock file.
  std::optional<RunLock> lock;
  if (fs::exists(run_dir / "manifest.json")) {
    try {
      lock.emplace(run_dir);
    } catch (const ConfigError& e) {
      outcome.status = RunStatus::bad_input;
      outcome.error = e.what();
      return outcome;
    }
  }
  ScratchDir prompts("resume-prompts");
  RecordedRun rec;
  try {
    rec = read_recorded_run(run_dir, prompts.path());
  } catch (const std::exception& e) {
    outcome.status = RunStatus::bad_input;
    outcome.error = e.what();
    return outcome;
  }
  const std::string status = rec.manifest.value("status", "");
  const auto known = manifest_status(status);
  if (known != ManifestStatus::running && known != ManifestStatus::interrupted) {
    outcome.status = RunStatus::bad_input;
    outcome.error = fmt::format(
        "{}:1:1: status: the run is '{}'; only a run that was killed ('running') or stopped by a signal "
        "('interrupted') is resumed",
        (run_dir / "manifest.json").string(), status);
    return outcome;
  }

  // Without its cassette a killed LLM run's answers cannot be given again,
  // and at the metrics level no output would show that they differ.
  const nlohmann::json& doc = rec.doc.json;
  const bool llm = doc.contains("llm_backends") && doc["llm_backends"].is_object() && !doc["llm_backends"].empty();
  if (llm && doc.contains("outputs") && doc["outputs"].value("cassette", "") == "none") {
    outcome.status = RunStatus::bad_input;
    outcome.error = fmt::format(
        "{}:1:1: outputs.cassette: the run kept no cassette (none), so its LLM answers cannot be reproduced; run it "
        "again instead",
        (run_dir / "manifest.json").string());
    return outcome;
  }

  // The gate reads every output file: a damaged one is bad input, refused
  // before anything is run or written.
  std::unique_ptr<ResumeGate> gate;
  try {
    gate = std::make_unique<ResumeGate>(run_dir);
  } catch (const ConfigError& e) {
    outcome.status = RunStatus::bad_input;
    outcome.error = e.what();
    return outcome;
  }
  // A log's whole lines are JSON as the run wrote them: a line that is not
  // was changed, and is refused here rather than skipped by the reader of
  // the recorded answers or found only as a difference later.
  try {
    check_log_lines(*gate, run_dir);
  } catch (const ConfigError& e) {
    outcome.status = RunStatus::bad_input;
    outcome.error = e.what();
    return outcome;
  }
  nlohmann::json cut = nlohmann::json::object();
  for (const auto& [file, bytes] : gate->cuts()) cut[file] = bytes;
  nlohmann::json resumes = rec.manifest.value("resumes", nlohmann::json::array());
  resumes.push_back({{"started_utc", utc_timestamp()}, {"torn_bytes_cut", cut}});

  DocumentRun spec;
  spec.out = run_dir;
  spec.progress = progress;
  spec.overrides = rec.overrides;
  spec.resume = gate.get();
  spec.resume_manifest = rec.manifest;
  spec.manifest_extra = {{"resumes", resumes}};
  spec.check_plugins = [&](const nlohmann::json& plugins) {
    outcome.warnings = changed_plugins(rec.manifest.value("plugins", nlohmann::json::array()), plugins, false);
    for (const auto& w : outcome.warnings) host_logger().warn("{}", w);
  };
  const RunOutcome run = run_document(std::move(rec.doc), spec);
  outcome.status = run.status;
  outcome.metrics = run.metrics;
  outcome.error = run.error;
  outcome.refused = run.status != RunStatus::complete && !gate->is_open();
  return outcome;
}

}  // namespace arcmas
