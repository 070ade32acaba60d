#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "arcmas/toolkit/band_mode.hpp"
#include "base/errors.hpp"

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

class Switches final : public Metric {
 public:
  Switches(int mv, std::size_t n_mv, std::vector<char> conditioning)
      : mv_(mv), last_(n_mv, -1), started_(n_mv, 0), conditioning_(std::move(conditioning)) {}
  void sample(const SampleView& s) override {
    for (std::size_t i = 0; i < last_.size(); ++i) {
      if (mv_ >= 0 && static_cast<std::size_t>(mv_) != i) continue;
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

}  // namespace

MetricSet::MetricSet(const std::vector<MetricConfig>& configs, const MetricResolver& resolve,
                     std::size_t n_mv) {
  for (const auto& c : configs) {
    auto col = [&] { return resolve.signal(c.signal, c.measured, c.pointer + "/signal"); };
    auto reference = [&] {
      Reference r;
      r.value = c.ref;
      if (!c.ref_signal.empty()) r.col = resolve.signal(c.ref_signal, false, c.pointer + "/ref");
      return r;
    };
    // mv_hours, energy: the position of an MV column in the MV's range.
    auto position = [&](std::size_t column) {
      const auto range = resolve.mv_range ? resolve.mv_range(column) : std::nullopt;
      if (!range)
        throw KeyError(c.pointer + "/signal", "'" + c.signal + "' is not an MV column (an input or its _act); " +
                                                  c.kind + " integrates an MV's position in its range");
      return *range;
    };
    const double scale = c.scale, power = c.power;
    std::unique_ptr<Metric> m;
    if (c.kind == "time_above" || c.kind == "time_below")
      m = std::make_unique<TimeThreshold>(col(), c.threshold, c.kind == "time_above");
    else if (c.kind == "min" || c.kind == "max")
      m = std::make_unique<Extreme>(col(), c.kind == "max");
    else if (c.kind == "iae")
      m = std::make_unique<ErrorIntegral>(col(), reference(), absolute);
    else if (c.kind == "ise")
      m = std::make_unique<ErrorIntegral>(col(), reference(), square);
    else if (c.kind == "iae_above")
      m = std::make_unique<ErrorIntegral>(col(), reference(), positive_part);
    else if (c.kind == "overshoot")
      m = std::make_unique<Overshoot>(col(), reference(), c.from, c.to);
    else if (c.kind == "settling_time")
      m = std::make_unique<SettlingTime>(col(), reference(), c.from, c.to, c.band, c.tolerance);
    else if (c.kind == "integral")
      m = std::make_unique<Integral>(col(), [scale](double x) { return scale * x; }, 1.0);
    else if (c.kind == "mv_hours") {
      const std::size_t column = col();
      const auto [lo, span] = position(column);
      m = std::make_unique<Integral>(column, [lo = lo, span = span](double x) { return (x - lo) / span; }, 1.0 / 3600.0);
    } else if (c.kind == "energy") {
      if (!(power > 0)) throw KeyError(c.pointer + "/power", "an energy metric needs power > 0 [W]");
      const std::size_t column = col();
      const auto [lo, span] = position(column);
      m = std::make_unique<Integral>(
          column, [power, lo = lo, span = span](double x) { return power * (x - lo) / span; }, 1.0 / 3.6e6);
    } else if (c.kind == "switches")
      m = std::make_unique<Switches>(c.mv.empty() ? -1 : resolve.mv(c.mv, c.pointer + "/mv"), n_mv,
                                     resolve.conditioning);
    else if (c.kind == "conditioned") {
      // A stage this arbiter does not have counts nothing: one scenario
      // serves architectures with and without, say, a rate limit.
      int stage = -1;
      if (!c.stage.empty()) {
        stage = resolve.element ? resolve.element(c.stage) : -1;
        if (stage < 0 || static_cast<std::size_t>(stage) >= resolve.conditioning.size() ||
            !resolve.conditioning[static_cast<std::size_t>(stage)])
          stage = -2;
      }
      m = std::make_unique<Conditioned>(c.mv.empty() ? -1 : resolve.mv(c.mv, c.pointer + "/mv"), n_mv, stage);
    }
    else if (c.kind == "mode_flips") {
      if (c.period <= 0) throw KeyError(c.pointer + "/period", "must be > 0");
      SignalBand rule;
      if (!c.signal.empty()) {
        if (!(c.pb > 0)) throw KeyError(c.pointer + "/pb", "classifying a signal needs pb > 0");
        if (c.constraint != "lower" && c.constraint != "upper")
          throw KeyError(c.pointer + "/constraint", "classifying a signal needs constraint: lower or upper");
        rule = SignalBand{true, col(), c.ref, c.pb,
                          c.constraint == "upper" ? sdk::band::Constraint::upper : sdk::band::Constraint::lower};
      }
      const std::size_t agent = c.agent.empty() ? ModeFlips::kNoAgent : resolve.agent(c.agent);
      if (agent == ModeFlips::kNoAgent && !rule.enabled)
        throw KeyError(c.pointer, "mode_flips needs an agent of the architecture or a signal to classify");
      // An agent that reports no mode would count nothing: without a signal
      // to classify instead, that is a mistake, not a count of 0.
      if (agent != ModeFlips::kNoAgent && !rule.enabled && resolve.reports_mode && !resolve.reports_mode(agent))
        throw KeyError(c.pointer + "/agent", "agent '" + c.agent +
                                                 "' reports no mode; give signal, pb, constraint and ref to classify "
                                                 "its CV instead");
      m = std::make_unique<ModeFlips>(agent, rule, c.period);
    } else
      throw KeyError(c.pointer + "/kind", "unknown metric kind '" + c.kind + "'");
    names_.push_back(c.name);
    metrics_.push_back(std::move(m));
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
