#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "arcmas/toolkit/band_mode.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"

namespace arcmas {

namespace {

class TimeThreshold final : public Metric {
 public:
  TimeThreshold(std::size_t col, double threshold, bool above)
      : col_(col), threshold_(threshold), above_(above) {}
  void sample(const SampleView& s) override {
    const double x = s.values[col_];
    if (above_ ? x > threshold_ : x < threshold_) seconds_ += s.dt_s;
  }
  double value() const override { return seconds_ / 3600.0; }

 private:
  std::size_t col_;
  double threshold_;
  bool above_;
  double seconds_{0};
};

class Extreme final : public Metric {
 public:
  Extreme(std::size_t col, bool is_max) : col_(col), max_(is_max) {
    v_ = max_ ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  void sample(const SampleView& s) override {
    const double x = s.values[col_];
    v_ = max_ ? std::max(v_, x) : std::min(v_, x);
  }
  double value() const override { return v_; }

 private:
  std::size_t col_;
  bool max_;
  double v_;
};

// Rectangle-rule integral of g(x) on the sample grid.
class Integral final : public Metric {
 public:
  Integral(std::size_t col, std::function<double(double)> g, double out_scale)
      : col_(col), g_(std::move(g)), out_scale_(out_scale) {}
  void sample(const SampleView& s) override { sum_ += g_(s.values[col_]) * s.dt_s; }
  double value() const override { return sum_ * out_scale_; }

 private:
  std::size_t col_;
  std::function<double(double)> g_;
  double out_scale_;
  double sum_{0};
};

// A reference: a constant, or a signal column read at each sample.
struct Reference {
  double value{0.0};
  std::size_t col{kConstant};
  static constexpr std::size_t kConstant = static_cast<std::size_t>(-1);
  double at(const double* values) const { return col == kConstant ? value : values[col]; }
};

// Rectangle-rule integral of g(x - ref) on the sample grid.
class ErrorIntegral final : public Metric {
 public:
  ErrorIntegral(std::size_t col, Reference ref, double (*g)(double)) : col_(col), ref_(ref), g_(g) {}
  void sample(const SampleView& s) override { sum_ += g_(s.values[col_] - ref_.at(s.values)) * s.dt_s; }
  double value() const override { return sum_; }

 private:
  std::size_t col_;
  Reference ref_;
  double (*g_)(double);
  double sum_{0};
};

double absolute(double e) { return std::fabs(e); }
double square(double e) { return e * e; }
double positive_part(double e) { return std::max(0.0, e); }

// The response to a step at `from`, over the window [from, to). The step
// is the reference at the window's first sample (the new setpoint: give
// `from` as the time of the step) minus the signal there.
class StepResponse : public Metric {
 public:
  StepResponse(std::size_t col, Reference ref, SimTime from, SimTime to) : col_(col), ref_(ref), from_(from), to_(to) {}
  void sample(const SampleView& s) override {
    if (s.t_us < from_ || (to_ >= 0 && s.t_us >= to_)) return;
    const double x = s.values[col_], r = ref_.at(s.values);
    if (!started_) {
      const double d = r - x;
      step_ = std::fabs(d) > 1e-12 * std::max(1.0, std::fabs(r)) ? d : 0.0;
      started_ = true;
    }
    t_last_ = s.t_us;
    dt_s_ = s.dt_s;
    observe(s.t_us, x, r);
  }

 protected:
  virtual void observe(SimTime t, double x, double r) = 0;
  std::string no_step_reason() const {
    if (!started_) return "its window holds no sample";
    return "there is no step: at the start of its window the signal already equals the reference";
  }

  std::size_t col_;
  Reference ref_;
  SimTime from_, to_;
  bool started_{false};
  double step_{0.0};  // reference - signal at the first sample; 0: none
  double dt_s_{0.0};
  SimTime t_last_{0};
};

// Largest excursion past the reference in the direction of the step, in
// percent of the step; 0 when the signal never crosses the reference.
class Overshoot final : public StepResponse {
 public:
  using StepResponse::StepResponse;
  double value() const override {
    if (step_ == 0.0) return std::numeric_limits<double>::quiet_NaN();
    return 100.0 * std::max(0.0, step_ > 0 ? above_ : below_) / std::fabs(step_);
  }
  std::string undefined_reason() const override { return no_step_reason(); }

 private:
  void observe(SimTime, double x, double r) override {
    above_ = std::max(above_, x - r);
    below_ = std::max(below_, r - x);
  }
  double above_{0.0}, below_{0.0};
};

// Time from `from` until the signal stays within the band around the
// reference for the rest of the window [s]; 0 when it never leaves it.
// The band's half-width is `tolerance` when given, else band * |step|.
class SettlingTime final : public StepResponse {
 public:
  SettlingTime(std::size_t col, Reference ref, SimTime from, SimTime to, double band, double tolerance)
      : StepResponse(col, ref, from, to), band_(band), tolerance_(tolerance) {}
  double value() const override {
    if (!started_ || !(half_width() > 0)) return std::numeric_limits<double>::quiet_NaN();
    if (!last_outside_) return 0.0;
    if (*last_outside_ == t_last_) return std::numeric_limits<double>::quiet_NaN();
    return to_seconds(*last_outside_ - from_) + dt_s_;
  }
  std::string undefined_reason() const override {
    if (!started_ || !(half_width() > 0)) return no_step_reason() + " (an absolute tolerance needs none)";
    return "the signal is still outside its band at the end of the window";
  }

 private:
  double half_width() const { return tolerance_ > 0 ? tolerance_ : band_ * std::fabs(step_); }
  void observe(SimTime t, double x, double r) override {
    if (std::fabs(x - r) > half_width()) last_outside_ = t;
  }
  double band_, tolerance_;
  std::optional<SimTime> last_outside_;
};

// With @p effective, only the samples where the command sits on no bound
// count: a winner whose MV is at its clip's or range's bound (tied to it,
// or clipped there) moved nothing off it, so the winner before and after
// such samples is compared.
class Switches final : public Metric {
 public:
  Switches(int mv, std::size_t n_mv, std::vector<char> conditioning, bool effective)
      : mv_(mv), last_(n_mv, -1), started_(n_mv, 0), conditioning_(std::move(conditioning)), effective_(effective) {}
  void sample(const SampleView& s) override {
    for (std::size_t i = 0; i < last_.size(); ++i) {
      if (mv_ >= 0 && static_cast<std::size_t>(mv_) != i) continue;
      if (effective_ && s.at_bound && s.at_bound[i]) continue;
      const int32_t w = s.winners[i];
      // A conditioning stage reported as the winner (an arbiter written
      // before conditioning stages were told apart) is no change of winner.
      if (w >= 0 && static_cast<std::size_t>(w) < conditioning_.size() && conditioning_[w]) continue;
      if (started_[i] && w != last_[i]) ++count_;
      last_[i] = w;
      started_[i] = 1;
    }
  }
  double value() const override { return static_cast<double>(count_); }

 private:
  int mv_;
  std::vector<int32_t> last_;
  std::vector<char> started_;
  std::vector<char> conditioning_;
  bool effective_;
  long count_{0};
};

class Conditioned final : public Metric {
 public:
  /** @p stage: the element counted, -1 any conditioning stage, -2 one the arbiter lacks. */
  Conditioned(int mv, std::size_t n_mv, int stage) : mv_(mv), n_mv_(n_mv), stage_(stage) {}
  void sample(const SampleView& s) override {
    if (stage_ == -2) return;
    for (std::size_t i = 0; i < n_mv_; ++i) {
      if (mv_ >= 0 && static_cast<std::size_t>(mv_) != i) continue;
      const int32_t c = s.conditioned[i];
      if (c >= 0 && (stage_ < 0 || c == stage_)) ++count_;
    }
  }
  double value() const override { return static_cast<double>(count_); }

 private:
  int mv_;
  std::size_t n_mv_;
  int stage_;
  long count_{0};
};

// A signal classified as a banded constraint defender would classify it
// (arcmas/toolkit/band_mode.hpp): for architectures whose agents report no mode.
struct SignalBand {
  bool enabled{false};
  std::size_t col{0};
  double sp{0}, pb{1};
  sdk::band::Constraint constraint{sdk::band::Constraint::lower};
  int32_t mode(const double* values) const {
    return sdk::band::mode_of(sdk::band::violation(constraint, values[col], sp), pb);
  }
};

class ModeFlips final : public Metric {
 public:
  ModeFlips(std::size_t agent, SignalBand rule, SimTime period) : agent_(agent), rule_(rule), period_(period) {}
  void sample(const SampleView& s) override {
    if (s.t_us % period_ != 0) return;
    int32_t m = agent_ != kNoAgent ? s.modes[agent_] : -1;
    if (m < 0 && rule_.enabled) m = rule_.mode(s.values);
    if (started_ && m != last_) ++count_;
    last_ = m;
    started_ = true;
  }
  double value() const override { return static_cast<double>(count_); }
  static constexpr std::size_t kNoAgent = static_cast<std::size_t>(-1);

 private:
  std::size_t agent_;
  SignalBand rule_;
  SimTime period_;
  int32_t last_{-1};
  bool started_{false};
  long count_{0};
};

// The factories: each reads its metric's keys and builds it.

std::size_t column(const MetricConfig& c, const MetricResolver& resolve) {
  return resolve.signal(c.signal, c.measured, c.pointer + "/signal");
}

Reference reference(const MetricConfig& c, const MetricResolver& resolve) {
  Reference r;
  r.value = c.ref;
  if (!c.ref_signal.empty()) r.col = resolve.signal(c.ref_signal, false, c.pointer + "/ref");
  return r;
}

// mv_hours, energy: the position of an MV column in the MV's range.
std::pair<double, double> mv_range(const MetricConfig& c, const MetricResolver& resolve, std::size_t col) {
  const auto range = resolve.mv_range ? resolve.mv_range(col) : std::nullopt;
  if (!range)
    throw KeyError(c.pointer + "/signal", "'" + c.signal + "' is not an MV column (an input or its _act); " + c.kind +
                                              " integrates an MV's position in its range");
  return *range;
}

int mv_of(const MetricConfig& c, const MetricResolver& resolve) {
  return c.mv.empty() ? -1 : resolve.mv(c.mv, c.pointer + "/mv");
}

template <bool kAbove>
std::unique_ptr<Metric> make_time_threshold(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  return std::make_unique<TimeThreshold>(column(c, r), c.threshold, kAbove);
}

template <bool kMax>
std::unique_ptr<Metric> make_extreme(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  return std::make_unique<Extreme>(column(c, r), kMax);
}

template <double (*kG)(double)>
std::unique_ptr<Metric> make_error_integral(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  return std::make_unique<ErrorIntegral>(column(c, r), reference(c, r), kG);
}

std::unique_ptr<Metric> make_overshoot(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  return std::make_unique<Overshoot>(column(c, r), reference(c, r), c.from, c.to);
}

std::unique_ptr<Metric> make_settling_time(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  return std::make_unique<SettlingTime>(column(c, r), reference(c, r), c.from, c.to, c.band, c.tolerance);
}

std::unique_ptr<Metric> make_integral(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  const double scale = c.scale;
  return std::make_unique<Integral>(
      column(c, r), [scale](double x) { return scale * x; }, 1.0);
}

std::unique_ptr<Metric> make_mv_hours(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  const std::size_t col = column(c, r);
  const auto [lo, span] = mv_range(c, r, col);
  return std::make_unique<Integral>(
      col, [lo = lo, span = span](double x) { return (x - lo) / span; }, 1.0 / 3600.0);
}

std::unique_ptr<Metric> make_energy(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  const double power = c.power;
  if (!(power > 0)) throw KeyError(c.pointer + "/power", "an energy metric needs power > 0 [W]");
  const std::size_t col = column(c, r);
  const auto [lo, span] = mv_range(c, r, col);
  return std::make_unique<Integral>(
      col, [power, lo = lo, span = span](double x) { return power * (x - lo) / span; }, 1.0 / 3.6e6);
}

template <bool effective>
std::unique_ptr<Metric> make_switches(const MetricConfig& c, const MetricResolver& r, std::size_t n_mv) {
  return std::make_unique<Switches>(mv_of(c, r), n_mv, r.conditioning, effective);
}

std::unique_ptr<Metric> make_conditioned(const MetricConfig& c, const MetricResolver& r, std::size_t n_mv) {
  // A stage this arbiter does not have counts nothing: one scenario
  // serves architectures with and without, say, a rate limit.
  int stage = -1;
  if (!c.stage.empty()) {
    stage = r.element ? r.element(c.stage) : -1;
    if (stage < 0 || static_cast<std::size_t>(stage) >= r.conditioning.size() ||
        !r.conditioning[static_cast<std::size_t>(stage)])
      stage = -2;
  }
  return std::make_unique<Conditioned>(mv_of(c, r), n_mv, stage);
}

std::unique_ptr<Metric> make_mode_flips(const MetricConfig& c, const MetricResolver& r, std::size_t) {
  if (c.period <= 0) throw KeyError(c.pointer + "/period", "must be > 0");
  SignalBand rule;
  if (!c.signal.empty()) {
    if (!(c.pb > 0)) throw KeyError(c.pointer + "/pb", "classifying a signal needs pb > 0");
    if (c.constraint != "lower" && c.constraint != "upper")
      throw KeyError(c.pointer + "/constraint", "classifying a signal needs constraint: lower or upper");
    rule = SignalBand{true, column(c, r), c.ref, c.pb,
                      c.constraint == "upper" ? sdk::band::Constraint::upper : sdk::band::Constraint::lower};
  }
  const std::size_t agent = c.agent.empty() ? ModeFlips::kNoAgent : r.agent(c.agent);
  if (agent == ModeFlips::kNoAgent && !rule.enabled)
    throw KeyError(c.pointer, "mode_flips needs an agent of the architecture or a signal to classify");
  // An agent that reports no mode would count nothing: without a signal
  // to classify instead, that is a mistake, not a count of 0.
  if (agent != ModeFlips::kNoAgent && !rule.enabled && r.reports_mode && !r.reports_mode(agent))
    throw KeyError(c.pointer + "/agent", "agent '" + c.agent +
                                             "' reports no mode; give signal, pb, constraint and ref to classify "
                                             "its CV instead");
  return std::make_unique<ModeFlips>(agent, rule, c.period);
}

bool reads(const MetricKind& kind, const std::string& key) {
  return std::find(kind.keys.begin(), kind.keys.end(), key) != kind.keys.end();
}

// A key the kind does not read would be ignored: refused, where the user
// wrote it (the schema's defaults fill some in for every kind).
void check_keys(const MetricKind& kind, const MetricConfig& c) {
  // Only a step response has a window; on any other kind the keys would be
  // ignored and the value taken over the whole run.
  if (!reads(kind, "from"))
    for (const char* key : {"from", "to"})
      if (std::find(c.given.begin(), c.given.end(), key) != c.given.end()) {
        std::vector<std::string> windowed;
        for (const auto& k : metric_kinds())
          if (reads(k, "from")) windowed.push_back(k.name);
        throw KeyError(c.pointer + "/" + key,
                       fmt::format("a '{}' metric covers the whole run; only {} take 'from' and 'to'", c.kind,
                                   fmt::join(windowed, " and ")));
      }
  for (const auto& key : c.written)
    if (!reads(kind, key))
      throw KeyError(child_pointer(c.pointer, key),
                     fmt::format("a '{}' metric takes no '{}'; it takes {}", c.kind, key, fmt::join(kind.keys, ", ")));
}

/** A table cell: one line, the column separator escaped. */
std::string cell(const std::string& text) {
  std::string out;
  for (char ch : text) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
  return out;
}

}  // namespace

// The registry: one line per kind, in the order the schemas' enum lists
// them. The keys are those a kind reads besides `kind`, sorted; a key not
// listed is refused where it was written. Adding a kind is a class above,
// a line here, and `arcmas describe --metric-kinds > docs/reference/metric-kinds.md`.
const std::vector<MetricKind>& metric_kinds() {
  static const std::vector<MetricKind> kinds = {
      {"time_above", {"on", "signal", "threshold"}, {"signal"}, "time with x > threshold [h]", make_time_threshold<true>},
      {"time_below", {"on", "signal", "threshold"}, {"signal"}, "time with x < threshold [h]", make_time_threshold<false>},
      {"min", {"on", "signal"}, {"signal"}, "the smallest sample of x [x's unit]", make_extreme<false>},
      {"max", {"on", "signal"}, {"signal"}, "the largest sample of x [x's unit]", make_extreme<true>},
      {"iae", {"on", "ref", "signal"}, {"signal"}, "Σ |x − ref| Δt, ref a number or a signal [x's unit · s]", make_error_integral<absolute>},
      {"ise", {"on", "ref", "signal"}, {"signal"}, "Σ (x − ref)² Δt, ref a number or a signal [x's unit² · s]", make_error_integral<square>},
      {"iae_above", {"on", "ref", "signal"}, {"signal"}, "Σ max(0, x − ref) Δt, ref a number or a signal [x's unit · s]", make_error_integral<positive_part>},
      {"overshoot", {"from", "on", "ref", "signal", "to"}, {"signal"},
       "over the window [from, to): the step is s = ref − x at its first sample; "
       "100 · max(0, max sign(s) (x − ref)) / |s| [% of the step]",
       make_overshoot},
      {"settling_time", {"band", "from", "on", "ref", "signal", "to", "tolerance"}, {"signal"},
       "from `from` to the end of the last sample with |x − ref| > w, w = tolerance or band · |s| (band 0.02 "
       "unless given); 0 if x never leaves the band [s]",
       make_settling_time},
      {"integral", {"on", "scale", "signal"}, {"signal"}, "Σ scale · x Δt [x's unit · s]", make_integral},
      {"mv_hours", {"on", "signal"}, {"signal"},
       "signal an MV or its `_act`: Σ (u − min)/(max − min) Δt / 3600, [min, max] the MV's range from the plant "
       "[h at full range]",
       make_mv_hours},
      {"energy", {"on", "power", "signal"}, {"power", "signal"}, "signal an MV or its `_act`: Σ power · (u − min)/(max − min) Δt / 3.6e6 [kWh, power in W]", make_energy},
      {"switches", {"mv"}, {},
       "changes of the element whose request reaches the MV (default: every MV, summed); conditioning stages are "
       "not winners [count]",
       make_switches<false>},
      {"effective_switches", {"mv"}, {},
       "as `switches`, over the samples where the MV sits on no bound (its network's final clip, the plant's "
       "range): changes of the element that holds the MV off its bounds; a winner whose request equals a bound, "
       "or is clipped to it, moved nothing [count]",
       make_switches<true>},
      {"conditioned", {"mv", "stage"}, {},
       "samples (per MV) in which a conditioning stage (`stage`, default any: `clip`, `rate_limit`) changed the "
       "value; 0 for an arbiter without it [count]",
       make_conditioned},
      {"mode_flips", {"agent", "constraint", "on", "pb", "period", "ref", "signal"}, {},
       "changes of the agent's reported mode, sampled every `period` (default the operator period); without the "
       "agent, or for one that reports none, the band mode (IDLE/ACTIVE/SATURATED) of `signal` against `ref` ± "
       "pb/2 on the side `constraint` says [count]",
       make_mode_flips},
  };
  return kinds;
}

const MetricKind* find_metric_kind(const std::string& name) {
  for (const auto& k : metric_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

std::string metric_kinds_markdown() {
  std::string out =
      "# Metric kinds\n\n"
      "<!-- Generated by `arcmas describe --metric-kinds` from the engine's registry of metric kinds; "
      "a test checks that this page equals its output. -->\n\n"
      "A scenario's `metrics:` map names each metric and its `kind`. Every metric is accumulated on the sample "
      "grid (t = 0, Δt, …, up to the end of the run, Δt the sample period) by the rectangle rule, on the true "
      "state unless `on: measured`. `signal` and a string `ref` name trajectory columns: a state, its `_meas`, "
      "an MV, its `_act`, a disturbance or a schedule.\n\n"
      "| kind | keys | value [unit] |\n| --- | --- | --- |\n";
  for (const auto& k : metric_kinds()) {
    std::vector<std::string> keys;
    for (const auto& key : k.keys) {
      const bool required = std::find(k.required.begin(), k.required.end(), key) != k.required.end();
      keys.push_back("`" + key + "`" + (required ? " (required)" : ""));
    }
    out += fmt::format("| `{}` | {} | {} |\n", k.name, fmt::join(keys, ", "), cell(k.description));
  }
  out +=
      "\n`overshoot` and `settling_time` describe one step response: give `from` as the time of the step (the "
      "reference must already hold its new value there) and `to` as the end of the response (default: the end of "
      "the run); every other kind covers the whole run, and `from` or `to` on one is refused. So is any key that "
      "a metric's kind does not read (the table's keys): `threshold` on a `max` metric, say, would otherwise be "
      "ignored without a word.\n\n"
      "A metric the run leaves undefined is `null` in `metrics.json`, printed as `undefined`, with a warning "
      "saying why: an overshoot or relative band with no step (x already at ref at `from`), or a signal still "
      "outside its band at the end of the window. `mode_flips` on an agent that says in its `describe()` that it "
      "reports no mode, with no signal to classify instead, is refused before the run, as is `mv_hours` or "
      "`energy` on a column that is not an MV.\n";
  return out;
}

MetricSet::MetricSet(const std::vector<MetricConfig>& configs, const MetricResolver& resolve, std::size_t n_mv) {
  for (const auto& c : configs) {
    const MetricKind* kind = find_metric_kind(c.kind);
    if (!kind) throw KeyError(c.pointer + "/kind", "unknown metric kind '" + c.kind + "'");
    check_keys(*kind, c);
    names_.push_back(c.name);
    metrics_.push_back(kind->make(c, resolve, n_mv));
  }
}

nlohmann::json MetricSet::values() const {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const double v = metrics_[i]->value();
    out[names_[i]] = std::isnan(v) ? nlohmann::json() : nlohmann::json(v);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> MetricSet::undefined() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (std::isnan(metrics_[i]->value())) out.emplace_back(names_[i], metrics_[i]->undefined_reason());
  return out;
}

}  // namespace arcmas
