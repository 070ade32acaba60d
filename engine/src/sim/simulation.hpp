// One assembled run: the plant, its actuators and disturbances, the agents
// and the orchestrator (or a controller), wired together from a RunConfig,
// and the discrete-event loop that advances them.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/time.hpp"
#include "config/document.hpp"
#include "config/prompt_files.hpp"
#include "sim/event_queue.hpp"
#include "plant/integrator.hpp"
#include "llm/llm_router.hpp"
#include "sim/worker_pool.hpp"
#include "sim/metrics.hpp"
#include "plant/plant_system.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"
#include "plant/profile.hpp"
#include "output/recorder.hpp"
#include "config/run_config.hpp"

namespace arcmas {

struct RunStats {
  long samples{0};
  SolverStats solver;
  double wall_s{0};
};

/** Progress: simulated time reached and the run's duration. */
using ProgressFn = std::function<void(SimTime t, SimTime duration)>;

class Simulation {
 public:
  /** Load and create every plugin; ConfigError (located) on bad input. */
  Simulation(Document& doc, const RunConfig& config, PluginLoader& loader);
  ~Simulation();

  /** Run to the end. @p recorder may be null (no outputs). @p stop, when
   *  set, ends the run early with a RunError. */
  RunStats run(Recorder* recorder, const std::atomic<bool>* stop = nullptr,
               const ProgressFn& progress = {});

  /** The scenario's metrics plus the agents' summed counters (and, with
   *  LLM backends, llm_calls). */
  nlohmann::json metrics() const;
  /** Write every LLM call to @p path (the run directory's llm/calls.jsonl). */
  void record_llm_calls(const std::filesystem::path& path);
  bool uses_llm() const { return !router_->empty(); }
  /** name, version, path of every plugin in use, for the manifest. */
  nlohmann::json plugin_list() const;
  /** name, file, hash of every prompt template the architecture declares, for the manifest. */
  nlohmann::json prompt_list() const { return prompts_.manifest(); }
  const std::vector<std::string>& columns() const { return columns_; }
  /** Keep the MV commands of every arbitration for replay_integrator_only(). */
  void keep_command_history(bool on) { keep_history_ = on; }
  /** Integrate the plant alone over the recorded command history, with the
   *  same events and re-inits; returns the solver stats. For benchmarks. */
  SolverStats replay_integrator_only();

 private:
  enum EventKind : int { kBreakpoint, kSample, kPoll, kArbitrate, kMetrics, kRecord };

  void build_signals(Document& doc);
  void build_agents(Document& doc, PluginLoader& loader);
  void build_arbiter(Document& doc, PluginLoader& loader);
  void build_metrics(Document& doc);
  std::vector<double> steady_state() const;

  void on_breakpoint(SimTime t);
  void on_sample(SimTime t);
  void on_poll(SimTime t, std::size_t agent);
  /** Poll several concurrent agents due at @p t at once. */
  void on_polls(SimTime t, const std::vector<std::size_t>& agents);
  void on_arbitrate(SimTime t, Recorder* rec);
  void on_metrics(SimTime t);
  void on_record(SimTime t, Recorder* rec);
  void update_columns(SimTime t);
  void log_agent(SimTime t, std::size_t i, bool won, Recorder* rec);

  const RunConfig& config_;
  PromptFiles prompts_;  // read once; every agent and the arbiter get them in their context
  std::unique_ptr<PlantInstance> plant_;
  nlohmann::json plant_description_;
  std::vector<std::string> state_names_, input_names_, disturbance_names_, schedule_names_;
  std::vector<std::unique_ptr<Profile>> disturbance_profiles_, schedule_profiles_;
  std::unique_ptr<PlantSystem> system_;
  std::unique_ptr<Integrator> integrator_;
  std::vector<double> x_;
  std::vector<double> noise_sigma_;  // per state
  std::vector<std::uint64_t> noise_key_;
  std::vector<double> initial_commands_;

  // Signals the agents observe: measured states, disturbances, schedules.
  std::vector<std::string> signal_names_;
  std::vector<double> signals_;
  std::size_t first_disturbance_signal_{0}, first_schedule_signal_{0};

  struct Agent {
    ElementConfig config;
    std::size_t mv{0};
    std::unique_ptr<OperatorInstance> instance;
    bool log_every_poll{false};
    bool concurrent{false};
    bool polled{false};  // since the last arbitration
    int32_t mode{-1};
    int32_t logged_mode{-2};
    bool logged_won{false};
    SimTime last_log{-1};
    std::string mode_name;
  };
  std::vector<Agent> agents_;
  std::vector<double> proposals_;
  std::vector<int32_t> modes_;

  std::unique_ptr<LlmRouter> router_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<ArbiterInstance> arbiter_;
  std::vector<std::string> elements_;
  std::vector<double> mv_out_;
  std::vector<int32_t> winners_, logged_winners_;
  SimTime orchestrator_last_log_{-1};

  std::vector<std::string> columns_;
  std::vector<double> column_values_;
  std::size_t col_states_{0}, col_meas_{0}, col_cmd_{0}, col_act_{0}, col_dist_{0}, col_sched_{0};
  std::vector<std::size_t> act_inputs_;  // inputs that have a lag column
  std::unique_ptr<MetricSet> metrics_;

  bool reinit_{true};
  bool keep_history_{false};
  std::vector<std::pair<SimTime, std::vector<double>>> history_;
  std::vector<double> d_scratch_;
};

}  // namespace arcmas
