#include "trend_bias.hpp"

#include <algorithm>
#include <cmath>

namespace arcmas::plugins {

namespace {

using Kind = SelectorNetwork::Kind;
constexpr auto join = &SelectorNetwork::join;

// The stage kind an agent is a member of: Min or Max, the same in every
// stage it appears in.
Kind binding_kind(const SelectorNetwork& net, std::size_t agent, const std::string& key) {
  const std::string& name = net.agents()[agent];
  std::vector<Kind> kinds;
  for (std::size_t m = 0; m < net.n_mv(); ++m)
    for (const auto& s : net.stages(m))
      for (const auto& c : s.candidates)
        if ((s.kind == Kind::Min || s.kind == Kind::Max || s.kind == Kind::Direct) && c.source == agent)
          kinds.push_back(s.kind);
  if (kinds.empty())
    throw sdk::ParamError(key, "agent '" + name + "' is in no min or max stage; a trend bias needs one");
  for (Kind k : kinds)
    if (k == Kind::Direct)
      throw sdk::ParamError(key, "agent '" + name +
                                     "' starts its chain (direct): a direct stage has no binding direction");
  if (std::any_of(kinds.begin(), kinds.end(), [&](Kind k) { return k != kinds.front(); }))
    throw sdk::ParamError(key, "agent '" + name + "' is in both min and max stages: its binding direction is ambiguous");
  return kinds.front();
}

std::size_t index_in(const std::vector<std::string>& names, const std::string& name) {
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

}  // namespace

TrendBias::TrendBias(const sdk::Params& params, const sdk::Context& context,
                     const SelectorNetwork& network) {
  const auto& agent_names = network.agents();
  bias_.assign(agent_names.size(), 0.0);
  guarded_.assign(agent_names.size(), 0);
  std::vector<std::string> mvs;
  for (std::size_t m = 0; m < network.n_mv(); ++m) mvs.push_back(network.mv_name(m));
  auto mv_index = [&](const std::string& mv, const std::string& key) {
    const std::size_t i = index_in(mvs, mv);
    if (i == mvs.size()) throw sdk::ParamError(key, "unknown MV '" + mv + "'; expected one of " + join(mvs));
    return i;
  };

  if (params.has("trend")) {
    const auto trend = params.child("trend");
    const double period_s = context.period_s();
    const SimTime period_us = seconds_to_simtime(period_s);
    const SimTime window_us = trend.duration("window");
    if (period_us <= 0 || window_us < period_us || window_us % period_us != 0 || window_us / period_us > 1'000'000)
      throw sdk::ParamError(trend.path("window"),
                            "must be a whole number (1 to 10^6) of the orchestrator's periods of " +
                                nlohmann::json(period_s).dump() + " s, got " +
                                nlohmann::json(to_seconds(window_us)).dump() + " s");
    const auto intervals = static_cast<double>(window_us / period_us);
    full_scale_ = trend.positive("full_scale");
    max_bias_ = trend.positive("max_bias");

    const auto gains = trend.child("gains");
    if (!gains.raw().is_object() || gains.raw().empty())
      throw sdk::ParamError(trend.path("gains"), "expected {cv: {name, value}} with at least one CV");
    for (const auto& [cv, _] : gains.raw().items()) {
      const auto g = gains.child(cv);
      const std::size_t signal = context.signal_index(cv, gains.path(cv));
      const std::string name = g.string("name");
      if (name.empty()) throw sdk::ParamError(g.path("name"), "must not be empty");
      for (const auto& other : gains_)
        if (other.name == name) throw sdk::ParamError(g.path("name"), "tunable '" + name + "' is declared twice");
      const double value = g.number("value");
      if (!(value >= 0.0 && value <= kMaxGain))
        throw sdk::ParamError(g.path("value"), "must lie in [0, 500] s, got " + nlohmann::json(value).dump());
      const double deadband_per_min = g.number("deadband_per_min", 0.0);
      if (!(deadband_per_min >= 0.0 && std::isfinite(deadband_per_min)))
        throw sdk::ParamError(g.path("deadband_per_min"), "must be >= 0 [unit/min]");
      gains_.push_back({cv, name, value, deadband_per_min / 60.0});
      gain_signals_.push_back(signal);
      rates_.emplace_back(static_cast<std::size_t>(intervals), period_s);
    }

    const auto agents = trend.child("agents");
    if (!agents.raw().is_object() || agents.raw().empty())
      throw sdk::ParamError(trend.path("agents"), "expected {agent: {cv, side, setpoint, band}} with at least one agent");
    for (const auto& [name, _] : agents.raw().items()) {
      const auto a = agents.child(name);
      const std::size_t idx = index_in(agent_names, name);
      if (idx == agent_names.size())
        throw sdk::ParamError(agents.path(name), "unknown agent '" + name + "'; expected one of " + join(agent_names));
      Agent ag{};
      ag.agent = idx;
      ag.sign = binding_kind(network, idx, agents.path(name)) == Kind::Max ? 1.0 : -1.0;
      ag.mv = index_in(mvs, network.agent_mvs()[idx]);
      const std::string cv = a.string("cv");
      ag.cv = context.signal_index(cv, a.path("cv"));
      auto g = std::find_if(gains_.begin(), gains_.end(), [&](const Gain& x) { return x.cv == cv; });
      if (g == gains_.end())
        throw sdk::ParamError(a.path("cv"), "no gain for CV '" + cv + "' under trend.gains");
      ag.gain = static_cast<std::size_t>(g - gains_.begin());
      const std::string side = a.string("side");
      if (side != "lower" && side != "upper")
        throw sdk::ParamError(a.path("side"), "expected lower or upper, got '" + side + "'");
      ag.lower = side == "lower";
      if (a.has("setpoint") && a.raw().at("setpoint").is_number()) {
        ag.sp_constant = true;
        ag.sp = a.number("setpoint");
      } else {
        ag.sp_signal = context.signal_index(a.string("setpoint"), a.path("setpoint"));
      }
      ag.band = a.positive("band");
      agents_.push_back(ag);
    }
  }

  if (params.has("guards")) {
    for (const auto& g : params.list("guards")) {
      Guard guard{};
      guard.signal = context.signal_index(g.string("signal"), g.path("signal"));
      if (g.has("below") == g.has("above"))
        throw sdk::ParamError(g.has("below") ? g.path("above") : g.path("below"),
                              "a guard needs exactly one of below and above");
      guard.below = g.has("below");
      guard.threshold = g.number(guard.below ? "below" : "above");
      guard.mv = mv_index(g.string("mv"), g.path("mv"));
      const std::string forbid = g.string("forbid");
      if (forbid != "raise" && forbid != "lower")
        throw sdk::ParamError(g.path("forbid"), "expected raise or lower, got '" + forbid + "'");
      guard.forbidden = forbid == "raise" ? 1.0 : -1.0;
      guards_.push_back(guard);
    }
  }
}

void TrendBias::update(const double* signals) {
  for (std::size_t i = 0; i < rates_.size(); ++i) rates_[i].push(signals[gain_signals_[i]]);
  active_ = false;
  for (const Agent& a : agents_) {
    double b = 0.0;
    const double k = gains_[a.gain].value;
    if (k > 0.0) {
      const double r = rates_[a.gain].rate();
      const double y = signals[a.cv];
      const double sp = a.sp_constant ? a.sp : signals[a.sp_signal];
      const bool near = a.lower ? y <= sp + a.band : y >= sp - a.band;
      const bool toward = a.lower ? r < 0.0 : r > 0.0;
      const double excess = std::fabs(r) - gains_[a.gain].deadband;
      if (near && toward && excess > 0.0) b = a.sign * std::min(k * excess * full_scale_ / a.band, max_bias_);
    }
    char guarded = 0;
    for (const Guard& g : guards_) {
      const bool on = g.below ? signals[g.signal] < g.threshold : signals[g.signal] > g.threshold;
      if (on && g.mv == a.mv && b * g.forbidden > 0.0) b = 0.0, guarded = 1;
    }
    bias_[a.agent] = b;
    guarded_[a.agent] = guarded;
    if (b != 0.0) active_ = true;
  }
}

}  // namespace arcmas::plugins
