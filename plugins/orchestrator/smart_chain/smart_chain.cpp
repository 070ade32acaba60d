#include "smart_chain.hpp"

#include <cmath>
#include <optional>

#include "smart_chain_schema.hpp"

namespace arcmas::plugins {

namespace {

std::optional<double> margin_of(const sdk::Params& p) {
  if (!p.has("takeover_margin")) return std::nullopt;
  return p.positive("takeover_margin");
}

// A bound or a value as a reader writes it: 600, not 600.0.
double band_of(const sdk::Params& p) {
  if (!p.has("hold_band")) return 0.0;
  const double band = p.number("hold_band");
  if (!(band >= 0.0 && std::isfinite(band))) throw sdk::ParamError("hold_band", "must be >= 0 [MV units]");
  return band;
}

std::string number_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15)
    return std::to_string(static_cast<long long>(v));
  return nlohmann::json(v).dump();
}

}  // namespace

SmartChain::SmartChain(const sdk::Params& params, const sdk::Context& context, sdk::Host& host)
    : network_(params, context, host, "smart_chain"),
      trend_(params, context, network_),
      dwell_(network_, margin_of(params), band_of(params)) {
  dwell_s_ = params.duration_s("dwell", 0.0);
  if (!(dwell_s_ >= 0.0 && dwell_s_ <= kMaxDwell))
    throw sdk::ParamError("dwell", "must lie in [0, 600] s (0: off), got " + number_text(dwell_s_));
  dwell_.set_dwell(seconds_to_simtime(dwell_s_));
  for (const auto& g : trend_.gains())
    if (g.name == kDwellName)
      throw sdk::ParamError("trend.gains." + g.cv + ".name", std::string("'") + kDwellName + "' is the dwell's tunable");
  adjusted_.assign(network_.agents().size(), 0.0);
}

void SmartChain::arbitrate(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) {
  trend_.update(in.signals);
  // With no bias the proposals go in untouched, bit for bit.
  const double* proposals = in.proposals;
  if (trend_.active() && in.n_proposals == adjusted_.size()) {
    for (std::size_t i = 0; i < adjusted_.size(); ++i) adjusted_[i] = in.proposals[i] + trend_.bias()[i];
    proposals = adjusted_.data();
  } else if (in.n_proposals == adjusted_.size()) {
    adjusted_.assign(in.proposals, in.proposals + in.n_proposals);
  }
  dwell_.begin(in.t_us);
  network_.evaluate(in, proposals, out, &dwell_);
}

nlohmann::json SmartChain::record() const {
  nlohmann::json r = network_.record();
  const auto& names = network_.agents();
  const auto& elements = network_.elements();
  nlohmann::json trend = nlohmann::json::object(), guarded = nlohmann::json::array(),
                 held = nlohmann::json::array(), in_force = {{kDwellName, dwell_s_}};
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (trend_.bias()[i] != 0.0) trend[names[i]] = trend_.bias()[i];
    if (trend_.guarded()[i]) guarded.push_back(names[i]);
  }
  for (const auto& h : dwell_.holds())
    held.push_back({{"mv", network_.mv_name(h.mv)},
                    {"stage", h.stage},
                    {"holder", elements[h.holder]},
                    {"raw", elements[h.raw]},
                    {"u_held", h.u_held},
                    {"u_raw", h.u_raw}});
  for (const auto& g : trend_.gains()) in_force[g.name] = g.value;
  r["smart"] = {{"trend", trend}, {"guarded", guarded}, {"held", held}, {"in_force", in_force}};
  return r;
}

nlohmann::json SmartChain::tunables() const {
  nlohmann::json list = nlohmann::json::array();
  list.push_back({{"name", kDwellName},
                  {"unit", "s"},
                  {"min", kMinDwell},
                  {"max", kMaxDwell},
                  {"value", dwell_s_},
                  {"description",
                   "how long the agent that last won a min/max stage keeps it while its proposal still binds"}});
  for (const auto& g : trend_.gains())
    list.push_back({{"name", g.name},
                    {"unit", "s"},
                    {"min", 0.0},
                    {"max", TrendBias::kMaxGain},
                    {"value", g.value},
                    {"description", "look-ahead time of the trend bias on the proposals of the agents watching " +
                                        g.cv + " while " + g.cv + " approaches their constraint"}});
  return {{"tunables", list}};
}

void SmartChain::set_tunables(const nlohmann::json& update) {
  if (!update.is_object()) throw sdk::TunableError("expected a JSON object {name: number}, got " + update.dump());
  // Check everything first: the update is applied whole or not at all.
  std::optional<double> dwell;
  std::vector<std::optional<double>> gains(trend_.gains().size());
  for (const auto& [name, v] : update.items()) {
    double lo = 0.0, hi = 0.0;
    std::optional<double>* slot = nullptr;
    if (name == kDwellName) {
      lo = kMinDwell, hi = kMaxDwell, slot = &dwell;
    } else {
      for (std::size_t i = 0; i < gains.size(); ++i)
        if (trend_.gains()[i].name == name) lo = 0.0, hi = TrendBias::kMaxGain, slot = &gains[i];
    }
    if (!slot) {
      std::string known = kDwellName;
      for (const auto& g : trend_.gains()) known += ", " + g.name;
      throw sdk::TunableError("unknown tunable '" + name + "'; expected one of " + known);
    }
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw sdk::TunableError(name + ": expected a finite number, got " + v.dump());
    const double x = v.get<double>();
    if (!(x >= lo && x <= hi))
      throw sdk::TunableError(name + ": " + v.dump() + " is outside [" + number_text(lo) + ", " +
                              number_text(hi) + "]");
    *slot = x;
  }
  if (dwell) {
    dwell_s_ = *dwell;
    dwell_.set_dwell(seconds_to_simtime(dwell_s_));
  }
  for (std::size_t i = 0; i < gains.size(); ++i)
    if (gains[i]) trend_.gains()[i].value = *gains[i];
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::SmartChain, "smart_chain", "0.1.0", smart_chain_param_schema)
