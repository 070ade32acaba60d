// The merged run document (scenario + architecture + overrides), read into
// plain structs after schema validation. Every value keeps the JSON pointer
// it came from so later errors can still point at the YAML.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/time.hpp"
#include "config/document.hpp"
#include "config/limits.hpp"
#include "config/output_config.hpp"
#include "config/solver_config.hpp"

namespace arcmas {

struct ElementConfig {
  std::string name;  // agent name, or the plugin name for an orchestrator/controller
  std::string plugin;
  std::string mv;  // agents only
  SimTime period{0};
  SimTime log_period{0};
  std::string pointer;  // e.g. "/agents/3"
};

/** The supervisor: it ticks at t = 0, period, 2 period, ... (the
 *  scenario's supervisory_period) and proposes parameters to the
 *  orchestrator's tunables. */
struct SupervisorConfig {
  std::string plugin;
  SimTime period{0};       // supervisory_period
  SimTime rate_window{0};  // the window of the CV rates in its snapshot
  std::string pointer;     // "/supervisor"
};

struct ActuatorConfig {
  SimTime lag{0};           // first-order lag time constant; 0 = none
  std::string initial;                 // a schedule signal giving the initial command, or empty
  std::optional<double> initial_value;  // used when `initial` is empty; neither: the plant's nominal
};

struct MetricConfig {
  std::string name;
  std::string kind;
  std::string signal;
  double threshold{0};
  double ref{0};
  std::string ref_signal;  // iae, ise, iae_above, overshoot, settling_time: a signal as the reference
  SimTime from{0};         // overshoot, settling_time: the window [from, to) of the response
  SimTime to{-1};          // -1: the end of the run
  double band{0.02};       // settling_time: the band, a fraction of the step
  double tolerance{0};     // settling_time: an absolute band in the signal's unit (> 0 replaces band)
  double scale{0};
  double power{0};
  std::string mv;
  std::string stage;  // conditioned: the arbiter's conditioning stage, e.g. "clip"
  std::string agent;
  double pb{0};
  std::string constraint;
  SimTime period{0};
  bool measured{false};
  std::string pointer;
  /** The keys the metric's entry holds besides `kind`, and those of them an
   *  input wrote (not a schema's default): the metric registry refuses a
   *  key its kind does not read. */
  std::vector<std::string> given, written;
};

/** One column of `arcmas compare`'s table (the scenario's `report:` key). */
struct ReportColumn {
  std::string metric;         // a key of the scenario's metrics
  std::string header;         // as the table prints it
  std::string format{".4g"};  // fmt precision and type for table.md
  std::string pointer;
};

/** What the host does to a controller's command for one MV, at every
 *  step and in this order: clip it, then limit its move. */
struct MvConditioning {
  std::string mv;
  std::optional<std::pair<double, double>> clip;  // [lo, hi]
  std::optional<double> rate_limit;               // the MV's units per minute
  std::string pointer;                            // "/controller/conditioning/<mv>"
};

struct RunConfig {
  std::string scenario;
  std::string architecture;
  SimTime duration{0};
  SimTime sample_period{0};
  SimTime operator_period{0};
  SimTime record_period{0};
  SimTime log_period{0};
  SimTime warmup{0};
  std::uint64_t seed{0};
  SolverConfig solver;
  std::string plant_plugin;
  std::map<std::string, double> initial_state;
  std::map<std::string, ActuatorConfig> actuators;
  std::map<std::string, double> noise_sigma;
  std::vector<std::string> plugin_path;
  std::vector<ElementConfig> agents;
  ElementConfig arbiter;
  bool arbiter_is_controller{false};
  std::vector<MvConditioning> conditioning;  // a controller's, in the order written
  std::optional<SupervisorConfig> supervisor;
  std::vector<MetricConfig> metrics;
  std::vector<ReportColumn> report;  // empty: every metric, by name
  double llm_deadline_s{0};          // wall-clock budget of one poll's LLM calls
  OutputConfig outputs;
  Limits limits;  // the scenario's `limits` over the defaults
};

/** Which document read_run_config() reads: a merged run document, or a
 *  scenario or an architecture alone (`validate FILE`), whose checks are
 *  those that need only that file. */
enum class ConfigPart { run,
                        scenario,
                        architecture };

/** Read @p doc (already validated against schemas/run.schema.json, with the
 *  schema's defaults filled in: build_run_document does both). Throws
 *  ConfigError, located in the YAML, on values a schema cannot check
 *  (periods that are not multiples of the sample period, and so on). */
RunConfig read_run_config(Document& doc, ConfigPart part = ConfigPart::run);

}  // namespace arcmas
