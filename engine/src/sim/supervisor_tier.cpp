#include "sim/supervisor_tier.hpp"

#include <cmath>

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "base/errors.hpp"
#include "output/json_line.hpp"
#include "output/log.hpp"
#include "base/sha256.hpp"
#include "plugin/context_check.hpp"
#include "sim/assembly.hpp"

namespace arcmas {

namespace {

nlohmann::json or_null(const std::string& s) { return s.empty() ? nlohmann::json() : nlohmann::json(s); }

nlohmann::json values_of(const nlohmann::json& tunables) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& t : tunables.at("tunables")) out[t.at("name").get<std::string>()] = t.at("value");
  return out;
}

}  // namespace

SupervisorTier::SupervisorTier(SupervisorParts parts, RunState& state, Recorder* recorder)
    : in_(std::move(parts)),
      s_(state),
      rec_(recorder),
      calls_llm_(in_.router && !in_.router->empty()),
      tunables_(values_of(in_.arbiter->tunables())) {
  if (rec_) rec_->begin_supervisor();
}

std::vector<TierCounter> SupervisorTier::counters() const {
  return {{"supervisor_ticks", static_cast<double>(counts_.ticks)},
          {"supervisor_accepted", static_cast<double>(counts_.accepted)},
          {"supervisor_rejected", static_cast<double>(counts_.rejected)},
          {"supervisor_fallthroughs", static_cast<double>(counts_.fallthroughs)}};
}

void SupervisorTier::schedule(EventQueue& queue, int kind, SimTime start, SimTime) {
  // Every sample, after the measurement, to keep the window; the ticks are
  // the samples at whole multiples of the period from t = 0.
  queue.push_periodic(start, in_.sample_period, Phase::kSupervisor, 0, kind, 0);
}

void SupervisorTier::handle(const Event& event, EventQueue&) {
  const SimTime t = event.t_us;
  keep_sample(t);
  if (t >= 0 && t % in_.period == 0) tick(t);
}

void SupervisorTier::keep_sample(SimTime t) {
  const std::size_t n = in_.cvs.size();
  Sample s{t, std::vector<double>(s_.signals.begin(), s_.signals.begin() + static_cast<long>(n)), s_.winners};
  window_.push_back(std::move(s));
  const SimTime w = in_.rate_window;
  while (!window_.empty() && window_.front().t <= t - w) window_.pop_front();
}

double SupervisorTier::rate_per_min(std::size_t cv) const {
  // Least-squares slope of the samples in the window, about their mean time.
  const std::size_t n = window_.size();
  if (n < 2) return 0.0;
  const double t0 = to_seconds(window_.front().t);
  double st = 0, sy = 0;
  for (const auto& s : window_) st += to_seconds(s.t) - t0, sy += s.cvs[cv];
  const double mt = st / static_cast<double>(n), my = sy / static_cast<double>(n);
  double num = 0, den = 0;
  for (const auto& s : window_) {
    const double dt = to_seconds(s.t) - t0 - mt;
    num += dt * (s.cvs[cv] - my);
    den += dt * dt;
  }
  return den > 0 ? num / den * 60.0 : 0.0;
}

long SupervisorTier::winner_switches(std::size_t mv) const {
  long n = 0;
  int32_t last = -1;
  for (const auto& s : window_) {
    const int32_t w = s.winners[mv];
    if (w < 0) continue;
    if (last >= 0 && w != last) ++n;
    last = w;
  }
  return n;
}

nlohmann::json SupervisorTier::snapshot(SimTime t) const {
  nlohmann::json cvs = nlohmann::json::object();
  for (std::size_t i = 0; i < in_.cvs.size(); ++i)
    cvs[in_.cvs[i]] = {{"unit", i < in_.cv_units.size() ? in_.cv_units[i] : ""},
                              {"value", s_.signals[i]},
                              {"rate_per_min", rate_per_min(i)}};
  nlohmann::json mvs = nlohmann::json::object();
  for (std::size_t m = 0; m < in_.mvs.size(); ++m) {
    const int32_t w = s_.winners[m];
    const bool known = w >= 0 && static_cast<std::size_t>(w) < in_.elements.size();
    const StagePlace place = known ? in_.places[m][static_cast<std::size_t>(w)] : StagePlace{};
    mvs[in_.mvs[m]] = {{"value", s_.mv[m]},
                              {"winner", known ? nlohmann::json(in_.elements[static_cast<std::size_t>(w)]) : nlohmann::json()},
                              {"stage", place.stage >= 0 ? nlohmann::json(place.stage) : nlohmann::json()},
                              {"selector", or_null(place.selector)},
                              {"winner_switches", winner_switches(m)}};
  }
  nlohmann::json agents = nlohmann::json::array();
  for (std::size_t i = 0; i < in_.agents->size(); ++i) {
    const AgentSlot& a = (*in_.agents)[i];
    const bool proposed = s_.proposed[i] != 0;
    nlohmann::json mode;
    if (proposed && !s_.mode_names[i].empty())
      mode = s_.mode_names[i];
    else if (proposed && s_.modes[i] >= 0)
      mode = s_.modes[i];
    agents.push_back({{"name", a.config.name},
                      {"cv", or_null(a.cv)},
                      {"mv", a.config.mv},
                      {"proposal", proposed ? nlohmann::json(s_.proposals[i]) : nlohmann::json()},
                      {"mode", mode},
                      {"selector", or_null(a.selector)},
                      {"priority", a.priority >= 0 ? nlohmann::json(a.priority) : nlohmann::json()}});
  }
  return {{"t_s", to_seconds(t)},
          {"rate_window_s", to_seconds(in_.rate_window)},
          {"cvs", cvs},
          {"mvs", mvs},
          {"tunables", tunables_},
          {"regime", regime_ ? nlohmann::json(*regime_) : nlohmann::json()},
          {"agents", agents}};
}

void SupervisorTier::apply(const std::string& text, nlohmann::json& answer, std::string& outcome,
                           std::string& reason) {
  try {
    answer = sdk::parse_bounded_json(text);  // an answer too deep to recurse into is rejected
  } catch (const std::exception& e) {
    answer = text;
    outcome = "rejected";
    reason = std::string("the answer is not JSON: ") + e.what();
    return;
  }
  if (answer.is_object() && answer.value("keep", false) == true) {
    outcome = "kept";
    reason = answer.contains("reason") && answer.at("reason").is_string() ? answer.at("reason").get<std::string>()
                                                                          : "no reason given";
    return;
  }
  if (!answer.is_object() || !answer.contains("regime") || !answer.at("regime").is_string() ||
      !answer.contains("parameters") || !answer.at("parameters").is_object()) {
    outcome = "rejected";
    reason =
        "malformed answer: expected {\"regime\": string, \"parameters\": {name: number}, \"rationale\": "
        "string} or {\"keep\": true, \"reason\": string}";
    return;
  }
  const std::string refused = in_.arbiter->set_tunables(answer.at("parameters").dump());
  if (!refused.empty()) {
    outcome = "rejected";
    reason = refused;
    return;
  }
  outcome = "accepted";
  regime_ = answer.at("regime").get<std::string>();
  tunables_ = values_of(in_.arbiter->tunables());
}

void SupervisorTier::tick(SimTime t) {
  const nlohmann::json snap = snapshot(t);
  if (context_checks_enabled()) check_supervisor_snapshot(snap);
  const std::string snap_text = snap.dump();
  std::string text;
  {
    std::optional<LlmRouter::Window> window;
    if (calls_llm_) window.emplace(*in_.router, t);
    text = in_.supervisor->tick(t, snap_text);
    if (window) window->close();
  }
  nlohmann::json answer;
  std::string outcome, reason;
  apply(text, answer, outcome, reason);
  ++counts_.ticks;
  if (outcome == "accepted")
    ++counts_.accepted;
  else if (outcome == "rejected")
    ++counts_.rejected;
  else
    ++counts_.fallthroughs;
  if (outcome != "accepted")
    host_logger().warn("supervisor {}: t = {} s: answer {} ({}); the parameters in force stay", in_.supervisor->plugin_name(),
                       to_seconds(t), outcome, reason);
  if (!rec_) return;
  JsonLine line;
  line.number("t", to_seconds(t))
      .string("snapshot_sha256", sha256_hex(snap_text))
      .raw("snapshot", snap_text)
      .raw("answer", answer.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace))
      .string("outcome", outcome);
  if (!reason.empty()) line.string("reason", reason);
  if (regime_)
    line.string("regime", *regime_);
  else
    line.null("regime");
  line.raw("parameters", tunables_.dump()).raw("detail", in_.supervisor->record());
  rec_->supervisor_record(line.str());
}

std::unique_ptr<Tier> make_supervisor_tier(const TierSetting& s) {
  Assembly& a = s.assembly;
  if (!a.supervisor) return nullptr;
  SupervisorParts in;
  in.sample_period = a.config.sample_period;
  in.period = a.config.supervisor->period;
  in.rate_window = a.config.supervisor->rate_window;
  in.supervisor = a.supervisor.get();
  in.arbiter = a.arbiter.get();
  in.router = a.router.get();
  in.cvs = a.state_names;
  const auto states = a.plant_description.value("states", nlohmann::json::array());
  for (std::size_t i = 0; i < a.state_names.size(); ++i)
    in.cv_units.push_back(i < states.size() ? states[i].value("unit", std::string{}) : "");
  in.mvs = a.input_names;
  in.elements = a.elements;
  in.places = a.places;
  in.agents = &a.agents;
  return std::make_unique<SupervisorTier>(std::move(in), s.state, s.recorder);
}

}  // namespace arcmas
