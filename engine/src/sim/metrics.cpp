#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "arcmas/sdk/band_mode.hpp"
#include "config/config_error.hpp"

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
// (arcmas/sdk/band_mode.hpp): for architectures whose agents report no mode.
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
    const double ref = c.ref, scale = c.scale, power = c.power;
    std::unique_ptr<Metric> m;
    if (c.kind == "time_above" || c.kind == "time_below")
      m = std::make_unique<TimeThreshold>(col(), c.threshold, c.kind == "time_above");
    else if (c.kind == "min" || c.kind == "max")
      m = std::make_unique<Extreme>(col(), c.kind == "max");
    else if (c.kind == "iae")
      m = std::make_unique<Integral>(col(), [ref](double x) { return std::fabs(x - ref); }, 1.0);
    else if (c.kind == "iae_above")
      m = std::make_unique<Integral>(col(), [ref](double x) { return std::max(0.0, x - ref); }, 1.0);
    else if (c.kind == "integral")
      m = std::make_unique<Integral>(col(), [scale](double x) { return scale * x; }, 1.0);
    else if (c.kind == "mv_hours")
      m = std::make_unique<Integral>(col(), [](double x) { return x / 100.0; }, 1.0 / 3600.0);
    else if (c.kind == "energy") {
      if (!(power > 0)) throw KeyError(c.pointer + "/power", "an energy metric needs power > 0 [W]");
      m = std::make_unique<Integral>(col(), [power](double x) { return power * x / 100.0; },
                                     1.0 / 3.6e6);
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
      m = std::make_unique<ModeFlips>(agent, rule, c.period);
    } else
      throw KeyError(c.pointer + "/kind", "unknown metric kind '" + c.kind + "'");
    names_.push_back(c.name);
    metrics_.push_back(std::move(m));
  }
}

nlohmann::json MetricSet::values() const {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t i = 0; i < names_.size(); ++i) out[names_[i]] = metrics_[i]->value();
  return out;
}

}  // namespace arcmas
