#include "design/tune.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "design/step_test.hpp"

namespace arcmas::design {

namespace {

std::size_t index_of(const std::vector<PointValue>& values, const std::string& name) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (values[i].name == name) return i;
  return values.size();
}

std::string names_of(const std::vector<PointValue>& values) {
  std::string out;
  for (const auto& v : values) out += (out.empty() ? "" : ", ") + v.name;
  return out;
}

SolverConfig step_solver() {
  SolverConfig s;
  s.method = "cvode_bdf";
  s.rtol = 1e-10;
  s.atol = 1e-10;
  return s;
}

std::string pair_text(const PairTune& t) { return t.mv + ":" + t.cv; }

// One step, its window doubled until it settles.
FopdtFit settled_fit(HeldPlant& plant, const StepTest& base, const PairTune& pair, double max_window_s) {
  for (double window = 600.0;; window *= 2) {
    if (window > max_window_s) window = max_window_s;
    StepTest test = base;
    test.duration_s = window;
    test.dt_s = window / 3000.0;
    const StepResponse r = run_step_test(*plant.system, step_solver(), plant.x0, plant.u0, test);
    try {
      return fit_fopdt(r);
    } catch (const std::invalid_argument& e) {
      const std::string why = e.what();
      if (why.find("has not settled") != std::string::npos) {
        if (window < max_window_s) continue;
        throw ConfigError(fmt::format("--pair {}: a step of {:+g} {} does not settle within {:g} s (--max-window): {}",
                                      pair_text(pair), base.du, pair.mv_unit, max_window_s, why));
      }
      throw ConfigError(fmt::format("--pair {}: a step of {:+g} {} gives no first-order model: {}", pair_text(pair),
                                    base.du, pair.mv_unit, why));
    }
  }
}

StepPair step_pair(HeldPlant& plant, std::size_t mv, std::size_t cv, const PairTune& pair, const TuneRequest& req,
                   bool up, bool down, bool theta_from_lag) {
  StepPair s;
  if (up) s.up = settled_fit(plant, StepTest{mv, +pair.delta, cv, 0, 0}, pair, req.max_window_s);
  if (down) s.down = settled_fit(plant, StepTest{mv, -pair.delta, cv, 0, 0}, pair, req.max_window_s);
  std::vector<Fopdt> fits;
  if (s.up) fits.push_back(s.up->model);
  if (s.down) fits.push_back(s.down->model);
  for (const Fopdt& f : fits) {
    s.model.Kp += f.Kp / static_cast<double>(fits.size());
    s.model.tau += f.tau / static_cast<double>(fits.size());
    s.model.theta += f.theta / static_cast<double>(fits.size());
  }
  if (theta_from_lag) s.model.theta = pair.lag_s;
  try {
    s.pi = simc(s.model, req.rule);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(fmt::format("--pair {}: {}", pair_text(pair), e.what()));
  }
  return s;
}

nlohmann::json fit_json(const FopdtFit& f) {
  return {{"Kp", f.model.Kp}, {"tau_s", f.model.tau}, {"theta_s", f.model.theta}, {"residual", f.residual},
          {"two_point", {{"Kp", f.two_point.Kp}, {"tau_s", f.two_point.tau}, {"theta_s", f.two_point.theta}}}};
}

nlohmann::json step_pair_json(const StepPair& s) {
  return {{"up", s.up ? fit_json(*s.up) : nlohmann::json(nullptr)},
          {"down", s.down ? fit_json(*s.down) : nlohmann::json(nullptr)},
          {"model", {{"Kp", s.model.Kp}, {"tau_s", s.model.tau}, {"theta_s", s.model.theta}}},
          {"simc", {{"Kc", s.pi.Kc}, {"Ti_s", s.pi.Ti}, {"tau_c_s", s.pi.tau_c}}}};
}

double relative(double a, double b) { return b == 0 ? std::nan("") : (a - b) / std::fabs(b); }

}  // namespace

TuneResult tune_pairs(const TuneRequest& req) {
  if (req.pairs.empty()) throw ConfigError("design tune: give at least one --pair MV:CV");
  if (req.delta && !(*req.delta > 0 && std::isfinite(*req.delta)))
    throw ConfigError(fmt::format("--delta {}: expected a step > 0 in the MV's unit", *req.delta));
  TuneResult out{req, OperatingPoint::of_scenario(req.scenario, req.at), {}};
  const OperatingPoint& p = out.point;
  HeldPlant bare = p.held_plant(false);
  HeldPlant lagged = p.held_plant(true);
  for (const PairRequest& pr : req.pairs) {
    const std::size_t mv = index_of(p.inputs(), pr.mv), cv = index_of(p.states(), pr.cv);
    if (mv == p.inputs().size())
      throw ConfigError(fmt::format("--pair {}:{}: '{}' is no input of plant '{}' (its inputs: {})", pr.mv, pr.cv,
                                    pr.mv, p.plugin(), names_of(p.inputs())));
    if (cv == p.states().size())
      throw ConfigError(fmt::format("--pair {}:{}: '{}' is no state of plant '{}' (its states: {})", pr.mv, pr.cv,
                                    pr.cv, p.plugin(), names_of(p.states())));
    const InputInfo& in = p.input_infos()[mv];
    PairTune t;
    t.mv = pr.mv;
    t.cv = pr.cv;
    t.mv_unit = p.inputs()[mv].unit;
    t.cv_unit = p.states()[cv].unit;
    t.u0 = p.inputs()[mv].value;
    t.delta = req.delta ? *req.delta : 0.01 * (in.max - in.min);
    t.lag_s = p.lags_s()[mv];
    const bool up = !in.range_given || t.u0 + t.delta <= in.max;
    const bool down = !in.range_given || t.u0 - t.delta >= in.min;
    if (!up && !down)
      throw ConfigError(fmt::format(
          "--pair {}: a step of {:g} {} either way from {:g} leaves the range of '{}', {:g} to {:g}; give a smaller "
          "--delta",
          pair_text(t), t.delta, t.mv_unit, t.u0, t.mv, in.min, in.max));
    t.convention = step_pair(bare, mv, cv, t, req, up, down, /*theta_from_lag=*/true);
    if (t.lag_s > 0) t.lagged = step_pair(lagged, mv, cv, t, req, up, down, /*theta_from_lag=*/false);
    out.pairs.push_back(std::move(t));
  }
  return out;
}

nlohmann::json TuneResult::to_json() const {
  nlohmann::json pairs_json = nlohmann::json::array();
  for (const PairTune& t : pairs) {
    nlohmann::json j = {{"mv", t.mv}, {"cv", t.cv}, {"mv_unit", t.mv_unit}, {"cv_unit", t.cv_unit},
                        {"u0", t.u0}, {"delta", t.delta}, {"lag_s", t.lag_s},
                        {"convention", step_pair_json(t.convention)}};
    if (t.lagged) {
      j["lagged"] = step_pair_json(*t.lagged);
      j["lagged_vs_convention"] = {{"Kp", relative(t.lagged->model.Kp, t.convention.model.Kp)},
                                   {"tau", relative(t.lagged->model.tau, t.convention.model.tau)},
                                   {"theta", relative(t.lagged->model.theta, t.convention.model.theta)},
                                   {"Kc", relative(t.lagged->pi.Kc, t.convention.pi.Kc)},
                                   {"Ti", relative(t.lagged->pi.Ti, t.convention.pi.Ti)}};
    }
    pairs_json.push_back(std::move(j));
  }
  return {{"scenario", request.scenario.filename().string()},
          {"operating_point", point.to_json()},
          {"tau_c_rule", request.rule.text()},
          {"method",
           "symmetric steps +-delta from a steady state; first-order-plus-dead-time fit per step (two-point start, "
           "least squares); convention: steps without actuator lags, theta = the lag; lagged: steps with the lags, "
           "theta fitted"},
          {"pairs", pairs_json}};
}

std::string TuneResult::to_markdown() const {
  std::string s = fmt::format("# Step tests of {} ({})\n\nOperating point: {}\n\nSIMC rule: {}\n\n",
                              request.scenario.filename().string(), point.plugin(), point.text(),
                              request.rule.text());
  s += "## Tuning (steps without actuator lags, theta = the lag)\n\n";
  s += "| pair | step | Kp | tau [s] | theta [s] | residual (up, down) | Kc | Ti [s] |\n";
  s += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const PairTune& t : pairs) {
    const StepPair& c = t.convention;
    const std::string sign = c.up && c.down ? "+-" : c.up ? "+" : "-";
    const auto res = [](const std::optional<FopdtFit>& f) { return f ? fmt::format("{:.2g}", f->residual) : "-"; };
    s += fmt::format("| {} | {}{:g} {} from {:g}{} | {:.6g} {}/{} | {:.6g} | {:.6g} | {}, {} | {:.6g} {}/{} | {:.6g} |\n",
                     pair_text(t), sign, t.delta, t.mv_unit, t.u0, c.up && c.down ? "" : " (one way: a bound)",
                     c.model.Kp, t.cv_unit, t.mv_unit, c.model.tau, c.model.theta, res(c.up), res(c.down), c.pi.Kc,
                     t.mv_unit, t.cv_unit, c.pi.Ti);
  }
  bool any_lag = false;
  for (const PairTune& t : pairs) any_lag = any_lag || t.lagged.has_value();
  if (any_lag) {
    s += "\n## With the actuator lags inside the steps (theta fitted)\n\n";
    s += "| pair | Kp | tau [s] | theta [s] | Kc | Ti [s] | Kc vs above | Ti vs above |\n";
    s += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const PairTune& t : pairs) {
      if (!t.lagged) continue;
      const StepPair& l = *t.lagged;
      s += fmt::format("| {} | {:.6g} | {:.6g} | {:.6g} | {:.6g} | {:.6g} | {:+.2f} % | {:+.2f} % |\n", pair_text(t),
                       l.model.Kp, l.model.tau, l.model.theta, l.pi.Kc, l.pi.Ti,
                       100 * relative(l.pi.Kc, t.convention.pi.Kc), 100 * relative(l.pi.Ti, t.convention.pi.Ti));
    }
  }
  return s;
}

}  // namespace arcmas::design
