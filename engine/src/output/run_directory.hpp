// The run directory and its life: it is built in a hidden sibling and
// renamed into place with manifest.json already in it, so no reader (and
// no rerun) ever sees it without a manifest. The manifest says "running"
// from the start and is atomically replaced by "complete" or "failed" at
// the end; metrics.json exists only for a complete run. The recorder side writes
// trajectory.csv, agents/<name>.jsonl, orchestrator.jsonl and, with a
// supervisor, supervisor.jsonl; with a controller that logs its steps,
// controller.jsonl. What of it is written, and compressed or not, the run's
// `outputs` say (set_outputs; by default everything, plain): at level
// metrics the recorder side writes nothing.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "output/line_writer.hpp"
#include "config/output_config.hpp"
#include "output/recorder.hpp"
#include "output/run_lock.hpp"
#include "output/trajectory_writer.hpp"

namespace arcmas {

class ResumeGate;

class RunDirectory final : public Recorder {
 public:
  /** Create @p dir holding @p manifest. An existing empty directory is
   *  reused; any other existing path is a ConfigError unless @p force and it
   *  is an arcmas run directory (its manifest names the engine) containing
   *  none of @p inputs, in which case it is replaced. The run's lock
   *  (RunLock) is taken first and held while this object lives: a
   *  directory another process writes is neither reused nor replaced. */
  RunDirectory(const std::filesystem::path& dir, bool force, const nlohmann::json& manifest,
               const std::vector<std::filesystem::path>& inputs = {});

  /** Reopen the killed run @p dir for resume: nothing is created or
   *  replaced, and every writer goes through @p resume. The caller holds
   *  the run's RunLock, from before it read what is on disk. */
  RunDirectory(const std::filesystem::path& dir, ResumeGate* resume);

  const std::filesystem::path& path() const { return dir_; }

  /** Choose what the recorder side writes; before begin_trajectory. */
  void set_outputs(const OutputConfig& outputs) { outputs_ = outputs; }

  /** Write manifest.json atomically (a temporary file, then rename). Room
   *  for a slightly larger manifest stays reserved, so a "failed" manifest
   *  can still be written, in place, when the disk has filled up. */
  void write_manifest(const nlohmann::json& manifest) const;
  void write_metrics(const nlohmann::json& metrics) const;

  void begin_trajectory(const std::vector<std::string>& columns, std::size_t n_winners,
                        const std::vector<std::string>& elements) override;
  void trajectory_row(const double* values, const int32_t* winners) override;
  void begin_agents(const std::vector<std::string>& names) override;
  bool keeps_logs() const override { return records(); }
  void agent_record(std::size_t index, std::string_view json_line) override;
  void orchestrator_record(std::string_view json_line) override;
  void begin_supervisor() override;
  void supervisor_record(std::string_view json_line) override;
  void begin_controller() override;
  void controller_record(std::string_view json_line) override;
  void tick() override;
  void flush() override;
  /** Flush and end every file the recorder side writes (a compressed one
   *  gets its stream's end): after this their bytes are final. */
  void close();

 private:
  void write_atomically(const std::string& name, const std::string& text, bool reserve) const;
  bool records() const { return outputs_.level != OutputConfig::Level::metrics; }
  std::unique_ptr<LineWriter> log_writer(const std::string& name) const;
  std::optional<RunLock> lock_;  // created here, not reopened
  OutputConfig outputs_;
  std::filesystem::path dir_;
  ResumeGate* resume_{nullptr};
  std::unique_ptr<TrajectoryWriter> trajectory_;
  std::unique_ptr<LineWriter> orchestrator_;
  std::unique_ptr<LineWriter> supervisor_;
  std::unique_ptr<LineWriter> controller_;
  std::vector<std::unique_ptr<LineWriter>> agents_;
};

}  // namespace arcmas
