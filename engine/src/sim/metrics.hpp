// Scenario-declared metrics, accumulated on the sample grid over [0, duration).
// The engine knows only generic kinds; the scenario names signals:
//   time_above / time_below  hours with signal > / < threshold
//   min / max                extreme value
//   iae                      integral of |x - ref| dt  [unit of x * s]
//   iae_above                integral of max(0, x - ref) dt
//   integral                 integral of scale * x dt  [unit of x * s]
//   mv_hours                 integral of x / 100 dt  [h] (e.g. hours at full actuation)
//   energy                   integral of power * x / 100 dt  [kWh], power in W
//   switches                 changes of the winning element of one MV (or of
//                            every MV, summed): the element whose request
//                            reaches the MV, never a conditioning stage (a
//                            winner that is one counts as no change)
//   conditioned              samples in which a conditioning stage of the
//                            arbiter (`stage`, e.g. clip or rate_limit; any
//                            when omitted) changed one MV's value (or any
//                            MV's, counted per MV); 0 for an arbiter without
//                            that stage
//   mode_flips               changes of one agent's mode, sampled every `period`
//                            (default the operator period); when the agent is
//                            absent or reports no mode, the mode of a rule
//                            operator with band pb at ref on `signal`
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/time.hpp"
#include "config/run_config.hpp"

namespace arcmas {

/** What a metric may read at one sample. */
struct SampleView {
  SimTime t_us;
  double dt_s;                  // the sample period
  const double* values;         // the signal columns
  const int32_t* winners;       // per MV
  const int32_t* conditioned;   // per MV: the conditioning stage that changed it, -1 none
  const int32_t* modes;         // per agent (-1 when it has none)
};

/** How a metric finds its inputs; each throws KeyError(pointer, ...) for an unknown name. */
struct MetricResolver {
  std::function<std::size_t(const std::string& signal, bool measured, const std::string& pointer)> signal;
  std::function<int(const std::string& mv, const std::string& pointer)> mv;        // -1 = all
  /** The agent's index, or npos if the architecture has no such agent. */
  std::function<std::size_t(const std::string& agent)> agent;
  /** The arbiter's element of that name, or -1 if it has none. */
  std::function<int(const std::string& element)> element;
  /** Per element of the arbiter: 1 if it is a conditioning stage. */
  std::vector<char> conditioning;
};

class Metric {
 public:
  virtual ~Metric() = default;
  virtual void sample(const SampleView& s) = 0;
  virtual double value() const = 0;
};

class MetricSet {
 public:
  MetricSet(const std::vector<MetricConfig>& configs, const MetricResolver& resolve,
            std::size_t n_mv);
  void sample(const SampleView& s) {
    for (auto& m : metrics_) m->sample(s);
  }
  /** {name: number}, in the order the names sort. */
  nlohmann::json values() const;

 private:
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<Metric>> metrics_;
};

}  // namespace arcmas
