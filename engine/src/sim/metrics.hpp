// Scenario-declared metrics, accumulated on the sample grid over [0, duration).
// The engine knows only generic kinds; the scenario names signals. The kinds
// are the lines of one registry (metric_kinds()): a kind's name, the keys it
// reads, a one-line description and its factory. The dispatch, the refusal
// of a key a kind does not read and the docs' table come from it; a test
// holds the schemas' enum of kinds to it.
// A metric the run leaves undefined (an overshoot without a step, a
// response that never settles) is null in metrics.json, with a warning.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/time.hpp"
#include "config/run_config.hpp"

namespace arcmas {

/** What a metric may read at one sample. */
struct SampleView {
  SimTime t_us;
  double dt_s;                 // the sample period
  const double* values;        // the signal columns
  const int32_t* winners;      // per MV
  const int32_t* conditioned;  // per MV: the conditioning stage that changed it, -1 none
  const int32_t* modes;        // per agent (-1 when it has none)
  const char* at_bound;        // per MV: 1 while the command sits on its clip's or range's bound
};

/** How a metric finds its inputs; each throws KeyError(pointer, ...) for an unknown name. */
struct MetricResolver {
  std::function<std::size_t(const std::string& signal, bool measured, const std::string& pointer)> signal;
  std::function<int(const std::string& mv, const std::string& pointer)> mv;  // -1 = all
  /** The agent's index, or npos if the architecture has no such agent. */
  std::function<std::size_t(const std::string& agent)> agent;
  /** The arbiter's element of that name, or -1 if it has none. */
  std::function<int(const std::string& element)> element;
  /** Per element of the arbiter: 1 if it is a conditioning stage. */
  std::vector<char> conditioning;
  /** For a column that is an MV (or its actuator), {min, max - min} of its range. */
  std::function<std::optional<std::pair<double, double>>(std::size_t column)> mv_range;
  /** Whether agent @p agent reports a mode with its proposals. */
  std::function<bool(std::size_t agent)> reports_mode;
};

class Metric {
 public:
  virtual ~Metric() = default;
  virtual void sample(const SampleView& s) = 0;
  virtual double value() const = 0;
  /** Why value() is NaN (the metric is undefined for this run). */
  virtual std::string undefined_reason() const { return "undefined"; }
};

/** Builds one metric of a kind from its configuration; KeyError on bad input. */
using MetricFactory = std::unique_ptr<Metric> (*)(const MetricConfig& config, const MetricResolver& resolve,
                                                  std::size_t n_mv);

/** One line of the registry of metric kinds. */
struct MetricKind {
  std::string name;
  std::vector<std::string> keys;      // every key it reads besides `kind`, sorted
  std::vector<std::string> required;  // those of its keys it cannot do without (documented)
  std::string description;            // one line: what its value is, and its unit
  MetricFactory make;
};

/** Every metric kind, in the order the schemas list them. */
const std::vector<MetricKind>& metric_kinds();
/** The kind named @p name, or null. */
const MetricKind* find_metric_kind(const std::string& name);
/** The docs' page of metric kinds (docs/reference/metric-kinds.md), in Markdown. */
std::string metric_kinds_markdown();

class MetricSet {
 public:
  /** Refuses (KeyError, at the key) a key a metric's kind does not read,
   *  then builds each metric through its kind's factory. */
  MetricSet(const std::vector<MetricConfig>& configs, const MetricResolver& resolve,
            std::size_t n_mv);
  void sample(const SampleView& s) {
    for (auto& m : metrics_) m->sample(s);
  }
  /** {name: number}, in the order the names sort; null for a metric the
   *  run left undefined (see undefined()). */
  nlohmann::json values() const;
  /** {name, why} of each metric whose value is undefined for this run. */
  std::vector<std::pair<std::string, std::string>> undefined() const;

 private:
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<Metric>> metrics_;
};

}  // namespace arcmas
