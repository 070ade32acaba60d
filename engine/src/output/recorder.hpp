// Where a run's records go. The simulation calls these; the run directory
// implementation writes trajectory.csv, agents/<name>.jsonl, orchestrator.jsonl,
// (with a supervisor) supervisor.jsonl and (with a controller that logs its
// steps) controller.jsonl. A run without outputs (benchmarks) passes none.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace arcmas {

class Recorder {
 public:
  virtual ~Recorder() = default;
  /** Called once: the CSV columns (numbers, then one winner column per MV)
   *  and the names the winner indices refer to. */
  virtual void begin_trajectory(const std::vector<std::string>& columns, std::size_t n_winners,
                                const std::vector<std::string>& elements) = 0;
  /** One row: the numeric columns and the winner indices (-1: none). */
  virtual void trajectory_row(const double* values, const int32_t* winners) = 0;
  /** Whether the agent, orchestrator and controller lines are kept. A
   *  recorder that drops them (metrics-only outputs) is not handed any:
   *  building a record costs about as much as a rule agent's poll. */
  virtual bool keeps_logs() const { return true; }
  /** One JSON line for agent @p index (declared before the run with begin_agents). */
  virtual void agent_record(std::size_t index, std::string_view json_line) = 0;
  virtual void begin_agents(const std::vector<std::string>& names) = 0;
  virtual void orchestrator_record(std::string_view json_line) = 0;
  /** Called once, before the first supervisor_record, when the run has a supervisor. */
  virtual void begin_supervisor() = 0;
  /** One JSON line per supervisory tick (supervisor.jsonl). */
  virtual void supervisor_record(std::string_view json_line) = 0;
  /** Called once, before the first controller_record, when the run's
   *  controller logs its steps. */
  virtual void begin_controller() = 0;
  /** One JSON line per logged controller step (controller.jsonl). */
  virtual void controller_record(std::string_view json_line) = 0;
  /** Let buffered writers flush if their interval has passed. */
  virtual void tick() = 0;
  /** Flush everything (end of run, or before reporting a failure). */
  virtual void flush() = 0;
};

}  // namespace arcmas
