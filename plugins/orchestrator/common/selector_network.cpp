#include "selector_network.hpp"

#include <algorithm>
#include <stdexcept>

#include "arcmas/toolkit/dumped_json.hpp"

namespace arcmas::plugins {

std::string SelectorNetwork::join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

SelectorNetwork::SelectorNetwork(const sdk::Params& params, const sdk::Context& context,
                                 sdk::Host& host, const std::string& plugin)
    : plugin_(plugin) {
  for (const auto& a : context.agents()) {
    agents_.push_back(a.name);
    agent_mvs_.push_back(a.mv);
  }
  if (!params.has("mvs")) throw sdk::ParamError("mvs", "missing required parameter");
  const auto net = params.child("mvs");
  // Without a plant (an architecture validated alone) its inputs are the
  // networks given; else each network is of a plant input, and each input has one.
  std::vector<std::string> mvs;
  if (context.plant_known())
    mvs = context.mvs();
  else if (net.raw().is_object())
    for (const auto& [mv, _] : net.raw().items()) mvs.push_back(mv);
  for (const auto& [mv, _] : net.raw().items())
    if (std::find(mvs.begin(), mvs.end(), mv) == mvs.end())
      throw sdk::ParamError(net.path(mv),
                            "unknown MV '" + mv + "'; the plant's inputs are " + join(mvs));

  // Networks in the plant's input order, so elements are numbered in the
  // order they first appear; "clip" always comes last.
  for (const auto& mv : mvs) {
    if (!net.has(mv)) throw sdk::ParamError("mvs", "no network for MV '" + mv + "'");
    Network n{mv, {}, {}, {}, 0.0};
    n.last = context.initial_mv(mv);
    const auto stages = net.list(mv);
    if (stages.empty()) throw sdk::ParamError(net.path(mv), "a network needs at least one stage");
    for (std::size_t i = 0; i < stages.size(); ++i)
      n.stages.push_back(
          parse_stage(stages[i], net.path(mv) + "." + std::to_string(i), mv, context, i == 0));
    n.winners.assign(n.stages.size(), -1);
    n.values.assign(n.stages.size(), 0.0);
    networks_.push_back(std::move(n));
  }
  if (uses_clip_) clip_element_ = element("clip");
  if (uses_rate_limit_) rate_limit_element_ = element("rate_limit");
  for (const auto& a : agents_)
    if (std::find(elements_.begin(), elements_.end(), a) == elements_.end())
      host.warn(plugin_ + ": agent '" + a + "' appears in no network; its proposals are unused");

  for (std::size_t m = 0; m < networks_.size(); ++m) {
    record_order_.push_back(m);
    quoted_mvs_.push_back(sdk::quoted_json(networks_[m].mv));
  }
  std::sort(record_order_.begin(), record_order_.end(),
            [&](std::size_t a, std::size_t b) { return networks_[a].mv < networks_[b].mv; });
  for (const auto& e : elements_) quoted_elements_.push_back(sdk::quoted_json(e));
}

int SelectorNetwork::element(const std::string& name) {
  auto it = std::find(elements_.begin(), elements_.end(), name);
  if (it != elements_.end()) return static_cast<int>(it - elements_.begin());
  elements_.push_back(name);
  return static_cast<int>(elements_.size()) - 1;
}

const char* SelectorNetwork::kind_name(Kind k) {
  switch (k) {
    case Kind::Init: return "init";
    case Kind::Direct: return "direct";
    case Kind::Min: return "min";
    case Kind::Max: return "max";
    case Kind::Clip: return "clip";
    case Kind::RateLimit: return "rate_limit";
  }
  return "?";
}

SelectorNetwork::Stage SelectorNetwork::parse_stage(const sdk::Params& p, const std::string& key,
                                                    const std::string& mv, const sdk::Context& ctx,
                                                    bool first) {
  if (!p.raw().is_object() || p.raw().size() != 1)
    throw sdk::ParamError(key,
                          "a stage is an object with one key: init, direct, min, max, clip or rate_limit");
  const std::string kind = p.raw().begin().key();

  auto agent = [&](const std::string& name, const std::string& where) -> Candidate {
    auto it = std::find(agents_.begin(), agents_.end(), name);
    if (it == agents_.end())
      throw sdk::ParamError(where, "unknown agent '" + name + "'; expected one of " + join(agents_));
    const auto idx = static_cast<std::size_t>(it - agents_.begin());
    if (agent_mvs_[idx] != mv)
      throw sdk::ParamError(where, "agent '" + name + "' drives " + agent_mvs_[idx] + ", not " + mv);
    return {idx, element(name)};
  };

  const bool starts = kind == "init" || kind == "direct";
  if (starts != first)
    throw sdk::ParamError(p.path(kind), first ? "a network must start with init or direct"
                                              : "init and direct may only be the first stage");
  Stage s{};
  if (kind == "init") {
    s.kind = Kind::Init;
    const auto& v = p.raw().at("init");
    if (v.is_number()) {
      s.constant = v.get<double>();
      s.constant_init = true;
      s.candidates = {{0, element("init")}};
    } else {
      const std::string sig = p.string("init");
      s.candidates = {{ctx.signal_index(sig, p.path("init")), element(sig)}};
    }
  } else if (kind == "direct") {
    s.kind = Kind::Direct;
    s.candidates = {agent(p.string("direct"), p.path("direct"))};
  } else if (kind == "min" || kind == "max") {
    s.kind = kind == "min" ? Kind::Min : Kind::Max;
    const auto names = p.strings(kind);
    if (names.empty()) throw sdk::ParamError(p.path(kind), "needs at least one agent");
    for (std::size_t i = 0; i < names.size(); ++i)
      s.candidates.push_back(agent(names[i], p.path(kind) + "." + std::to_string(i)));
  } else if (kind == "clip") {
    s.kind = Kind::Clip;
    const auto& v = p.raw().at("clip");
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw sdk::ParamError(p.path("clip"), "expected [lo, hi]");
    s.lo = v[0].get<double>();
    s.hi = v[1].get<double>();
    if (!(s.lo <= s.hi)) throw sdk::ParamError(p.path("clip"), "lo must not exceed hi");
    uses_clip_ = true;  // "clip" is numbered after every other element
  } else if (kind == "rate_limit") {
    // Move suppression: the MV may change by at most rate [%/min] times the
    // arbitration period from the value set at the last arbitration.
    s.kind = Kind::RateLimit;
    const double rate = p.number("rate_limit");
    if (!(rate > 0)) throw sdk::ParamError(p.path("rate_limit"), "rate must be > 0 [%/min]");
    const double dt = ctx.period_s();
    if (!(dt > 0)) throw sdk::ParamError(p.path("rate_limit"), "needs the orchestrator's period");
    s.move_limit = sdk::MoveLimit(rate, dt);
    uses_rate_limit_ = true;
  } else {
    throw sdk::ParamError(p.path(kind), "unknown stage '" + kind +
                                            "'; expected init, direct, min, max, clip or rate_limit");
  }
  return s;
}

nlohmann::json SelectorNetwork::describe() const {
  // clip and rate_limit shape the value the selection passed on; they are
  // conditioning stages, not winners.
  nlohmann::json conditioning = nlohmann::json::array();
  if (uses_clip_) conditioning.push_back("clip");
  if (uses_rate_limit_) conditioning.push_back("rate_limit");
  // Each stage with its selector and members, so a host can tell an agent's
  // selector kind and priority (its stage index: later overrides earlier).
  nlohmann::json network = nlohmann::json::object();
  for (const auto& n : networks_) {
    auto& stages = network[n.mv] = nlohmann::json::array();
    for (std::size_t k = 0; k < n.stages.size(); ++k) {
      nlohmann::json members = nlohmann::json::array();
      for (const auto& c : n.stages[k].candidates) members.push_back(elements_[c.element]);
      const Stage& st = n.stages[k];
      nlohmann::json d = {{"stage", k}, {"selector", kind_name(st.kind)}, {"members", members}};
      // What the host needs to tell a request that equals a bound, and to
      // check a final clip against the plant's range.
      if (st.kind == Kind::Clip) {
        d["lo"] = st.lo;
        d["hi"] = st.hi;
      }
      if (st.kind == Kind::Init && st.constant_init) d["value"] = st.constant;
      stages.push_back(std::move(d));
    }
  }
  return {{"elements", elements_}, {"conditioning", conditioning}, {"network", network}};
}

SelectorNetwork::Selection SelectorNetwork::plain(const Stage& s, Selection in, const double* proposals) {
  Selection out = in;
  if (s.kind == Kind::Min) {
    for (const auto& c : s.candidates)
      if (proposals[c.source] < out.u) out = {proposals[c.source], c.element};
  } else if (s.kind == Kind::Max) {
    for (const auto& c : s.candidates)
      if (proposals[c.source] > out.u) out = {proposals[c.source], c.element};
  }
  return out;
}

void SelectorNetwork::evaluate(const sdk::ArbitrationInput& in, const double* proposals,
                               sdk::ArbitrationOutput& out, StageRule* rule) {
  if (in.n_proposals != agents_.size())
    throw std::runtime_error(plugin_ + ": expected " + std::to_string(agents_.size()) +
                             " proposals, got " + std::to_string(in.n_proposals));
  if (out.n_mv != networks_.size())
    throw std::runtime_error(plugin_ + ": expected " + std::to_string(networks_.size()) +
                             " MVs, got " + std::to_string(out.n_mv));
  for (std::size_t m = 0; m < networks_.size(); ++m) {
    auto& n = networks_[m];
    Selection v{0.0, -1};  // the value and the element that last changed it (for record())
    int agent = -1;        // the element whose request reaches the MV
    int stage = -1;        // the conditioning stage that last changed the value
    for (std::size_t k = 0; k < n.stages.size(); ++k) {
      const Stage& s = n.stages[k];
      switch (s.kind) {
        case Kind::Init:
          v = {s.constant_init ? s.constant : in.signals[s.candidates[0].source], s.candidates[0].element};
          break;
        case Kind::Direct:
          v = {proposals[s.candidates[0].source], s.candidates[0].element};
          break;
        case Kind::Min:
        case Kind::Max:
          v = rule ? rule->select(m, k, s, v, proposals) : plain(s, v, proposals);
          break;
        case Kind::Clip:
          if (v.u < s.lo) {
            v = {s.lo, stage = clip_element_};
          } else if (v.u > s.hi) {
            v = {s.hi, stage = clip_element_};
          }
          break;
        case Kind::RateLimit:
          if (s.move_limit.apply(n.last, v.u)) v.element = stage = rate_limit_element_;
          break;
      }
      if (s.kind != Kind::Clip && s.kind != Kind::RateLimit) agent = v.element;
      n.winners[k] = v.element;
      n.values[k] = v.u;
    }
    n.last = v.u;
    out.mv[m] = v.u;
    out.winner[m] = agent;
    if (out.conditioned) out.conditioned[m] = stage;
  }
}

void SelectorNetwork::write_record(std::string& out) const {
  out += '{';
  for (std::size_t k = 0; k < record_order_.size(); ++k) {
    const Network& n = networks_[record_order_[k]];
    if (k) out += ',';
    out += quoted_mvs_[record_order_[k]];
    out += ":[";
    for (std::size_t i = 0; i < n.winners.size(); ++i) {
      if (i) out += ',';
      const int w = n.winners[i];
      out += w >= 0 ? quoted_elements_[static_cast<std::size_t>(w)] : std::string_view("null");
    }
    out += ']';
  }
  out += '}';
}

nlohmann::json SelectorNetwork::record() const {
  nlohmann::json r = nlohmann::json::object();
  for (const auto& n : networks_) {
    auto& names = r[n.mv] = nlohmann::json::array();
    for (int w : n.winners) names.push_back(w >= 0 ? nlohmann::json(elements_[w]) : nlohmann::json());
  }
  return r;
}

}  // namespace arcmas::plugins
