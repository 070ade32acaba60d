#include "plant/profile.hpp"

#include <algorithm>

#include "arcmas/duration.hpp"
#include "base/errors.hpp"

namespace arcmas {

namespace {

double number_at(const nlohmann::json& v, const std::string& pointer) {
  if (!v.is_number()) throw KeyError(pointer, "expected a number, got " + v.dump());
  return v.get<double>();
}

SimTime duration_at(const nlohmann::json& v, const std::string& pointer) {
  if (auto d = sdk::duration_value(v)) return *d;
  // Profiles span hours: the examples say so.
  throw KeyError(pointer, sdk::not_a_duration(v, "3600, \"2 min\" or \"6 h\""));
}

class ConstantProfile final : public Profile {
 public:
  explicit ConstantProfile(double v) : v_(v) {}
  bool piecewise_constant() const override { return true; }

 protected:
  double do_value(SimTime) const override { return v_; }
  void collect_breakpoints(SimTime, std::vector<SimTime>&) const override {}

 private:
  double v_;
};

// A profile given by a table of (time, value) rows; each row's time is a
// breakpoint.
class TabulatedProfile : public Profile {
 public:
  TabulatedProfile(std::vector<SimTime> t, std::vector<double> v) : t_(std::move(t)), v_(std::move(v)) {}

 protected:
  void collect_breakpoints(SimTime horizon, std::vector<SimTime>& out) const override {
    for (SimTime t : t_)
      if (t > 0 && t < horizon) out.push_back(t);
  }
  std::vector<SimTime> t_;
  std::vector<double> v_;
};

// Piecewise constant: value v[i] from t[i] until t[i+1]; v[0] before t[0].
class StepsProfile final : public TabulatedProfile {
 public:
  using TabulatedProfile::TabulatedProfile;
  bool piecewise_constant() const override { return true; }

 protected:
  double do_value(SimTime t) const override {
    auto it = std::upper_bound(t_.begin(), t_.end(), t);
    if (it == t_.begin()) return v_.front();
    return v_[static_cast<std::size_t>(it - t_.begin()) - 1];
  }
};

// Piecewise linear between the rows, the end values held outside them.
class KnotsProfile final : public TabulatedProfile {
 public:
  using TabulatedProfile::TabulatedProfile;
  bool piecewise_constant() const override { return t_.size() == 1; }

 protected:
  double do_value(SimTime t) const override {
    if (t <= t_.front()) return v_.front();
    if (t >= t_.back()) return v_.back();
    // The integrator asks for nearby times again and again: try the last
    // interval before searching. (Evaluated from the simulation thread only.)
    std::size_t i = hint_;
    if (!(i > 0 && i < t_.size() && t_[i - 1] <= t && t < t_[i])) {
      auto it = std::upper_bound(t_.begin(), t_.end(), t);
      i = static_cast<std::size_t>(it - t_.begin());
      hint_ = i;
    }
    const double t0 = static_cast<double>(t_[i - 1]), t1 = static_cast<double>(t_[i]);
    const double w = (static_cast<double>(t) - t0) / (t1 - t0);
    return v_[i - 1] + w * (v_[i] - v_[i - 1]);
  }

 private:
  mutable std::size_t hint_{0};
};

class PulseProfile final : public Profile {
 public:
  PulseProfile(SimTime start, SimTime length, double amplitude)
      : start_(start), end_(start + length), amplitude_(amplitude) {}
  bool piecewise_constant() const override { return true; }

 protected:
  double do_value(SimTime t) const override { return (t >= start_ && t < end_) ? amplitude_ : 0.0; }
  void collect_breakpoints(SimTime horizon, std::vector<SimTime>& out) const override {
    for (SimTime t : {start_, end_})
      if (t > 0 && t < horizon) out.push_back(t);
  }

 private:
  SimTime start_, end_;
  double amplitude_;
};

}  // namespace

class SumProfile final : public Profile {
 public:
  explicit SumProfile(std::vector<std::unique_ptr<Profile>> parts) : parts_(std::move(parts)) {}
  bool piecewise_constant() const override {
    return std::all_of(parts_.begin(), parts_.end(),
                       [](const auto& p) { return p->piecewise_constant(); });
  }

 protected:
  double do_value(SimTime t) const override {
    double s = 0.0;
    for (const auto& p : parts_) s += p->do_value(t);
    return s;
  }
  void collect_breakpoints(SimTime horizon, std::vector<SimTime>& out) const override {
    for (const auto& p : parts_) p->collect_breakpoints(horizon, out);
  }

 private:
  std::vector<std::unique_ptr<Profile>> parts_;
};

class RepeatProfile final : public Profile {
 public:
  RepeatProfile(std::unique_ptr<Profile> inner, SimTime period)
      : inner_(std::move(inner)), period_(period) {}
  bool piecewise_constant() const override { return inner_->piecewise_constant(); }

 protected:
  double do_value(SimTime t) const override { return inner_->do_value(t % period_); }
  void collect_breakpoints(SimTime horizon, std::vector<SimTime>& out) const override {
    std::vector<SimTime> one;
    inner_->collect_breakpoints(period_, one);
    for (SimTime k = 0; k < horizon; k += period_) {
      if (k > 0) out.push_back(k);  // the wrap itself may be a jump
      for (SimTime t : one)
        if (k + t < horizon) out.push_back(k + t);
    }
  }

 private:
  std::unique_ptr<Profile> inner_;
  SimTime period_;
};

std::vector<SimTime> Profile::breakpoints(SimTime end) const {
  std::vector<SimTime> out;
  collect_breakpoints(end, out);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  out.erase(std::remove_if(out.begin(), out.end(), [&](SimTime t) { return t <= 0 || t >= end; }),
            out.end());
  return out;
}

namespace {

// [[time, value], ...] with strictly increasing times.
void parse_pairs(const nlohmann::json& list, const std::string& pointer, std::vector<SimTime>& t,
                 std::vector<double>& v) {
  if (!list.is_array() || list.empty())
    throw KeyError(pointer, "expected a non-empty list of [time, value] pairs");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string at = pointer + "/" + std::to_string(i);
    const auto& pair = list[i];
    if (!pair.is_array() || pair.size() != 2)
      throw KeyError(at, "expected a [time, value] pair, got " + pair.dump());
    SimTime ti = duration_at(pair[0], at + "/0");
    if (ti < 0) throw KeyError(at + "/0", "time must not be negative");
    if (!t.empty() && ti <= t.back())
      throw KeyError(at + "/0", "times must increase strictly");
    t.push_back(ti);
    v.push_back(number_at(pair[1], at + "/1"));
  }
}

std::unique_ptr<Profile> parse_form(const std::string& form, const nlohmann::json& body,
                                    const std::string& at) {
  if (form == "constant") return std::make_unique<ConstantProfile>(number_at(body, at));
  if (form == "staircase") {
    if (!body.is_object() || !body.contains("step") || !body.contains("levels"))
      throw KeyError(at, "a staircase needs 'step' and 'levels'");
    SimTime step = duration_at(body.at("step"), at + "/step");
    if (step <= 0) throw KeyError(at + "/step", "step must be > 0");
    const auto& levels = body.at("levels");
    if (!levels.is_array() || levels.empty())
      throw KeyError(at + "/levels", "expected a non-empty list of numbers");
    std::vector<SimTime> t;
    std::vector<double> v;
    for (std::size_t i = 0; i < levels.size(); ++i) {
      t.push_back(static_cast<SimTime>(i) * step);
      v.push_back(number_at(levels[i], at + "/levels/" + std::to_string(i)));
    }
    return std::make_unique<StepsProfile>(std::move(t), std::move(v));
  }
  if (form == "knots" || form == "steps") {
    std::vector<SimTime> t;
    std::vector<double> v;
    parse_pairs(body, at, t, v);
    if (form == "knots") return std::make_unique<KnotsProfile>(std::move(t), std::move(v));
    return std::make_unique<StepsProfile>(std::move(t), std::move(v));
  }
  if (form == "pulse") {
    for (const char* k : {"start", "duration", "amplitude"})
      if (!body.is_object() || !body.contains(k))
        throw KeyError(at, std::string("a pulse needs '") + k + "'");
    SimTime start = duration_at(body.at("start"), at + "/start");
    SimTime length = duration_at(body.at("duration"), at + "/duration");
    if (length <= 0) throw KeyError(at + "/duration", "duration must be > 0");
    return std::make_unique<PulseProfile>(start, length, number_at(body.at("amplitude"), at + "/amplitude"));
  }
  if (form == "sum") {
    if (!body.is_array() || body.empty()) throw KeyError(at, "expected a non-empty list of profiles");
    std::vector<std::unique_ptr<Profile>> parts;
    for (std::size_t i = 0; i < body.size(); ++i)
      parts.push_back(Profile::parse(body[i], at + "/" + std::to_string(i)));
    return std::make_unique<SumProfile>(std::move(parts));
  }
  throw KeyError(at, "unknown profile form '" + form +
                         "'; expected one of constant, knots, pulse, staircase, steps, sum");
}

}  // namespace

std::unique_ptr<Profile> Profile::parse(const nlohmann::json& spec, const std::string& pointer) {
  if (spec.is_number()) return std::make_unique<ConstantProfile>(spec.get<double>());
  if (!spec.is_object())
    throw KeyError(pointer, "expected a number or a profile object, got " + spec.dump());
  std::string form;
  for (const auto& [key, _] : spec.items()) {
    if (key == "repeat") continue;
    if (!form.empty())
      throw KeyError(pointer, "a profile has one form; found both '" + form + "' and '" + key + "'");
    form = key;
  }
  if (form.empty()) throw KeyError(pointer, "a profile needs one of constant, knots, pulse, staircase, steps, sum");
  auto inner = parse_form(form, spec.at(form), pointer + "/" + form);
  if (spec.contains("repeat")) {
    SimTime period = duration_at(spec.at("repeat"), pointer + "/repeat");
    if (period <= 0) throw KeyError(pointer + "/repeat", "repeat period must be > 0");
    return std::make_unique<RepeatProfile>(std::move(inner), period);
  }
  return inner;
}

}  // namespace arcmas
