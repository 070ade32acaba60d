#include "design/chain_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>

namespace arcmas::design {

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::error: return "error";
    case Severity::warning: return "warning";
    case Severity::note: return "note";
  }
  return "note";
}

namespace {

void add(std::vector<Finding>& out, Severity s, const char* rule, std::string pointer, std::string message) {
  out.push_back(Finding{s, rule, std::move(pointer), std::move(message)});
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "'" : ", '") + n + "'";
  return s;
}

bool pushes_up(const ChainAgent& a) { return *a.u_saturate > *a.u_idle; }

// ---- final-clip: the verdict the assembly reached (sim/final_clip.hpp).
void check_final_clip(const ChainFacts& f, const ChainLinearModel*, std::vector<Finding>& out) {
  for (const auto& mv : f.mvs) {
    const FinalClip& c = mv.final_clip;
    switch (c.verdict) {
      case FinalClip::Verdict::within: break;
      case FinalClip::Verdict::missing:
        add(out, Severity::warning, "final-clip", mv.pointer, c.message);
        break;
      case FinalClip::Verdict::outside:
        add(out, Severity::error, "final-clip", fmt::format("{}/{}/clip", mv.pointer, c.stage), c.message);
        break;
      case FinalClip::Verdict::undescribed:
        add(out, Severity::note, "final-clip", mv.pointer,
            fmt::format("the network of MV '{}' ends with a clip whose bounds {} does not describe: not checked "
                        "against the plant's range",
                        mv.name, f.arbiter));
        break;
    }
  }
}

// ---- selector-direction: a MAX member pushes up as its constraint binds,
// a MIN member down.
void check_selector_direction(const ChainFacts& f, const ChainLinearModel*, std::vector<Finding>& out) {
  std::vector<std::string> undirected;
  for (const auto& mv : f.mvs)
    for (const auto& st : mv.stages) {
      if (st.selector != "min" && st.selector != "max") continue;
      const bool max = st.selector == "max";
      for (std::size_t i = 0; i < st.members.size(); ++i) {
        const ChainAgent* a = f.agent(st.members[i]);
        if (!a) continue;
        if (!a->u_idle || !a->u_saturate) {
          if (std::find(undirected.begin(), undirected.end(), a->name) == undirected.end())
            undirected.push_back(a->name);
          continue;
        }
        if (pushes_up(*a) == max) continue;
        add(out, Severity::error, "selector-direction", st.member_pointer(i),
            fmt::format("'{}' is in a {} stage of {} but asks for {} {} as its constraint binds (u_idle {} -> "
                        "u_saturate {}): a {} stage takes a request only when it is {}, so it would take this "
                        "agent's when its constraint is met and drop it when it binds; put it in a {} stage, or "
                        "swap u_idle and u_saturate",
                        a->name, max ? "MAX" : "MIN", mv.name, max ? "less" : "more", mv.name, *a->u_idle,
                        *a->u_saturate, max ? "MAX" : "MIN", max ? "larger" : "smaller", max ? "MIN" : "MAX"));
      }
    }
  if (!undirected.empty())
    add(out, Severity::note, "selector-direction", f.architecture_pointer,
        fmt::format("{} describe{} no u_idle and u_saturate: {} direction is the sign of {} gain, which "
                    "gain-sign checks against the plant",
                    quoted_list(undirected), undirected.size() == 1 ? "s" : "", undirected.size() == 1 ? "its" : "their",
                    undirected.size() == 1 ? "its" : "their"));
}

// The sign of d CV / d MV that a defender's settings take the plant to
// have: an upper limit pushed up (or a lower one pushed down) lowers its CV
// by raising its MV, a negative gain.
int implied_sign(const ChainAgent& a) {
  const int push = pushes_up(a) ? 1 : -1;
  return *a.constraint == Side::upper ? -push : push;
}

// The model's G(0) and tau for an agent's pair, or none.
struct ModelPair {
  double gain, tau_s, cv_value;
};
std::optional<ModelPair> model_pair(const ChainLinearModel& m, const ChainAgent& a) {
  const auto mv = std::find(m.mvs.begin(), m.mvs.end(), a.mv) - m.mvs.begin();
  const auto cv = std::find(m.cvs.begin(), m.cvs.end(), a.cv) - m.cvs.begin();
  if (a.cv.empty() || mv == static_cast<std::ptrdiff_t>(m.mvs.size()) ||
      cv == static_cast<std::ptrdiff_t>(m.cvs.size()))
    return std::nullopt;
  return ModelPair{m.gain[cv][mv], m.tau_s[cv][mv], m.cv_values[cv]};
}

std::string unit_of(const ChainFacts& f, const std::string& mv) {
  for (const auto& m : f.mvs)
    if (m.name == mv) return m.unit;
  return "";
}

std::optional<double> span_of(const ChainFacts& f, const std::string& mv) {
  for (const auto& m : f.mvs)
    if (m.name == mv && m.range) return m.range->second - m.range->first;
  return std::nullopt;
}

// The MV's whole range moves the CV by less than this share of the CV's
// size at the point (1 + |y|): no effect worth a defender.
constexpr double kNoEffect = 1e-9;

bool moves(const ModelPair& p, double span) {
  return std::fabs(p.gain) * span > kNoEffect * (1.0 + std::fabs(p.cv_value));
}

// ---- mv-moves-cv: the agent's MV moves its CV at all.
void check_mv_moves_cv(const ChainFacts& f, const ChainLinearModel* m, std::vector<Finding>& out) {
  for (const auto& a : f.agents) {
    const auto p = model_pair(*m, a);
    const auto span = span_of(f, a.mv);
    if (!p || !span || moves(*p, *span)) continue;
    add(out, Severity::error, "mv-moves-cv", a.pointer + "/mv",
        fmt::format("'{}' defends {} with {}, but {} does not move {} (G(0) = {:g} at {}): the agent cannot "
                    "defend its constraint with this MV",
                    a.name, a.cv, a.mv, a.mv, a.cv, p->gain, m->point));
  }
}

// ---- gain-sign: the sign the defender's settings imply is the plant's.
void check_gain_sign(const ChainFacts& f, const ChainLinearModel* m, std::vector<Finding>& out) {
  for (const auto& a : f.agents) {
    const auto p = model_pair(*m, a);
    const auto span = span_of(f, a.mv);
    if (!p || !span || !moves(*p, *span)) continue;
    const int plant = p->gain > 0 ? 1 : -1;
    if (a.kc && *a.kc != 0.0 && !a.constraint) {
      // u = Kc (SP - y): feedback is negative when Kc has G(0)'s sign.
      if ((*a.kc > 0 ? 1 : -1) == plant) continue;
      add(out, Severity::error, "gain-sign", a.pointer + "/params/Kc",
          fmt::format("'{}' has Kc {:g}, but the plant's G(0) from {} to {} is {:g} at {}: with u = Kc (SP - y) "
                      "its feedback is positive and runs away; Kc must have G(0)'s sign",
                      a.name, *a.kc, a.mv, a.cv, p->gain, m->point));
      continue;
    }
    if (!a.constraint || !a.u_idle || !a.u_saturate) continue;
    if (implied_sign(a) == plant) continue;
    add(out, Severity::error, "gain-sign", a.pointer,
        fmt::format("'{}' ({} limit on {}, u_idle {} -> u_saturate {}) takes {} to {} as {} rises, but the plant's "
                    "G(0) from {} to {} is {:g} at {}: the agent drives its CV the wrong way; swap u_idle and "
                    "u_saturate (and its stage's MIN/MAX), or check its constraint",
                    a.name, *a.constraint == Side::upper ? "an upper" : "a lower", a.cv, *a.u_idle, *a.u_saturate,
                    a.cv, implied_sign(a) > 0 ? "rise" : "fall", a.mv, a.mv, a.cv, p->gain, m->point));
  }
}

// ---- rate-vs-tau: the slew limit lets the agent swing within 4 tau.
void check_rate_vs_tau(const ChainFacts& f, const ChainLinearModel* m, std::vector<Finding>& out) {
  for (const auto& a : f.agents) {
    if (!a.rate_max || !a.u_idle || !a.u_saturate) continue;
    const auto p = model_pair(*m, a);
    const auto span = span_of(f, a.mv);
    if (!p || !span || !(*span > 0) || !std::isfinite(p->tau_s) || !(p->tau_s > 0)) continue;
    const double swing = std::fabs(*a.u_saturate - *a.u_idle);
    const double needed = 1500.0 * swing / (*span * p->tau_s);
    if (*a.rate_max >= needed) continue;
    add(out, Severity::warning, "rate-vs-tau", a.pointer + "/params/rate_max",
        fmt::format("'{}' slews at {:g} %/min: its swing of {:g} {} on {} takes {:.0f} s, longer than four time constants "
                    "of its loop ({} -> {}, tau {:.0f} s at {}); the loop is paced by the slew limit, not by the "
                    "plant: {:.2g} %/min or more keeps up",
                    a.name, *a.rate_max, swing, unit_of(f, a.mv), a.mv, swing / (*a.rate_max / 100.0 * *span) * 60.0, a.mv, a.cv,
                    p->tau_s, m->point, needed));
  }
}

// ---- gain-consistency: the gain sign each defender implies, per (MV, CV).
void check_gain_consistency(const ChainFacts& f, const ChainLinearModel*, std::vector<Finding>& out) {
  struct Implied {
    const ChainAgent* agent;
    int sign;  // of d CV / d MV the agent's settings take the plant to have
  };
  std::map<std::pair<std::string, std::string>, std::vector<Implied>> pairs;
  std::vector<std::pair<std::string, std::string>> order;  // first appearance, for a stable output
  for (const auto& a : f.agents) {
    if (!a.constraint || !a.u_idle || !a.u_saturate || a.cv.empty()) continue;
    const int sign = implied_sign(a);
    const auto key = std::make_pair(a.mv, a.cv);
    if (!pairs.count(key)) order.push_back(key);
    pairs[key].push_back({&a, sign});
  }
  for (const auto& key : order) {
    const auto& list = pairs.at(key);
    const auto up = std::count_if(list.begin(), list.end(), [](const Implied& i) { return i.sign > 0; });
    const auto down = static_cast<std::ptrdiff_t>(list.size()) - up;
    if (up == 0 || down == 0) continue;
    const int minority = up < down ? 1 : down < up ? -1 : -list.front().sign;
    std::vector<std::string> others;
    for (const auto& i : list)
      if (i.sign != minority) others.push_back(i.agent->name);
    for (const auto& i : list) {
      if (i.sign != minority) continue;
      const ChainAgent& a = *i.agent;
      add(out, Severity::error, "gain-consistency", a.pointer,
          fmt::format("'{}' takes {} to {} as {} rises ({} limit it pushes {}), while {} take{} it to {}: the "
                      "plant has one gain from {} to {}, so one side has its constraint, or its u_idle and "
                      "u_saturate, the wrong way round",
                      a.name, a.cv, minority > 0 ? "rise" : "fall", a.mv,
                      *a.constraint == Side::upper ? "an upper" : "a lower", pushes_up(a) ? "up" : "down",
                      quoted_list(others), others.size() == 1 ? "s" : "", minority > 0 ? "fall" : "rise", a.mv, a.cv));
    }
  }
}

// ---- priority-order: a higher class has a later stage on every MV.
void check_priority_order(const ChainFacts& f, const ChainLinearModel*, std::vector<Finding>& out) {
  const bool any = std::any_of(f.agents.begin(), f.agents.end(),
                               [](const ChainAgent& a) { return a.priority != Priority::none; });
  if (!any) {
    if (!f.agents.empty())
      add(out, Severity::note, "priority-order", f.architecture_pointer,
        "no agent declares a priority: the order of safety, comfort and economics agents is not checked");
    return;
  }
  struct Placed {
    const ChainAgent* agent;
    const ChainStage* stage;
    std::size_t member;
  };
  for (const auto& mv : f.mvs) {
    std::vector<Placed> placed;  // each agent at its last stage, as the assembly places it
    for (const auto& st : mv.stages)
      for (std::size_t i = 0; i < st.members.size(); ++i) {
        const ChainAgent* a = f.agent(st.members[i]);
        if (!a || a->priority == Priority::none) continue;
        const auto it = std::find_if(placed.begin(), placed.end(), [&](const Placed& p) { return p.agent == a; });
        if (it != placed.end())
          *it = {a, &st, i};
        else
          placed.push_back({a, &st, i});
      }
    for (const auto& p : placed) {
      std::vector<std::string> later, same;
      for (const auto& q : placed) {
        if (q.agent->priority >= p.agent->priority) continue;
        const std::string item = fmt::format("'{}' ({}, stage {})", q.agent->name, priority_name(q.agent->priority),
                                             q.stage->index);
        if (q.stage->index > p.stage->index) later.push_back(item);
        if (q.stage->index == p.stage->index) same.push_back(item);
      }
      std::string list;
      for (const auto& s : later) list += (list.empty() ? "" : ", ") + s;
      if (!later.empty())
        add(out, p.agent->priority == Priority::safety ? Severity::error : Severity::warning, "priority-order",
            p.stage->member_pointer(p.member),
            fmt::format("'{}' ({}, stage {}) comes before {} on {}: the later stage has the last word, so {} it; "
                        "move '{}' to a stage after {}",
                        p.agent->name, priority_name(p.agent->priority), p.stage->index, list, mv.name,
                        later.size() == 1 ? "that agent outranks" : "those agents outrank", p.agent->name,
                        later.size() == 1 ? "it" : "them"));
      list.clear();
      for (const auto& s : same) list += (list.empty() ? "" : ", ") + s;
      if (!same.empty())
        add(out, Severity::warning, "priority-order", p.stage->member_pointer(p.member),
            fmt::format("'{}' ({}) shares stage {} of {} with {}: a stage gives none of its members priority over "
                        "another; give '{}' a stage of its own after it",
                        p.agent->name, priority_name(p.agent->priority), p.stage->index, mv.name, list,
                        p.agent->name));
    }
  }
}

// ---- unreachable: the interval of values each stage can pass on.
struct Interval {
  double lo{-std::numeric_limits<double>::infinity()};
  double hi{std::numeric_limits<double>::infinity()};
};

std::string range_text(const Interval& r, const std::string& unit) {
  return fmt::format("[{}, {}]{}", r.lo, r.hi, unit.empty() ? "" : " " + unit);
}

bool known_selector(const std::string& s) {
  return s == "init" || s == "direct" || s == "min" || s == "max" || s == "clip" || s == "rate_limit";
}

void check_unreachable(const ChainFacts& f, const ChainLinearModel*, std::vector<Finding>& out) {
  for (const auto& mv : f.mvs) {
    const auto& stages = mv.stages;
    if (!std::all_of(stages.begin(), stages.end(), [](const ChainStage& s) { return known_selector(s.selector); }))
      continue;  // a stage the check cannot follow: nothing is certain after it
    auto range_of = [&](const ChainStage& st, std::size_t i) {
      Interval r;
      if (st.selector == "init") {
        if (st.value) r = {*st.value, *st.value};
      } else if (const ChainAgent* a = f.agent(st.members[i]); a && a->request_range) {
        r = {a->request_range->first, a->request_range->second};
      }
      return r;
    };
    // Before each stage, the values the stages before it can pass on.
    std::vector<Interval> before(stages.size());
    Interval running;
    for (std::size_t k = 0; k < stages.size(); ++k) {
      before[k] = running;
      const ChainStage& st = stages[k];
      if ((st.selector == "init" || st.selector == "direct") && !st.members.empty()) {
        running = range_of(st, 0);
      } else if (st.selector == "min" || st.selector == "max") {
        for (std::size_t i = 0; i < st.members.size(); ++i) {
          const Interval r = range_of(st, i);
          if (st.selector == "min") {
            running.lo = std::min(running.lo, r.lo);
            running.hi = std::min(running.hi, r.hi);
          } else {
            running.lo = std::max(running.lo, r.lo);
            running.hi = std::max(running.hi, r.hi);
          }
        }
      } else if (st.selector == "clip" && st.lo && st.hi) {
        running.lo = std::clamp(running.lo, *st.lo, *st.hi);
        running.hi = std::clamp(running.hi, *st.lo, *st.hi);
      }
    }
    std::map<std::string, int> appearances;
    for (const auto& st : stages)
      for (const auto& m : st.members) ++appearances[m];

    for (std::size_t k = 0; k < stages.size(); ++k) {
      const ChainStage& st = stages[k];
      const bool min = st.selector == "min", max = st.selector == "max";
      if (!min && !max && st.selector != "init" && st.selector != "direct") continue;
      for (std::size_t i = 0; i < st.members.size(); ++i) {
        const std::string& name = st.members[i];
        if (appearances[name] != 1) continue;
        const Interval r = range_of(st, i);
        Interval w = r;  // the values it can pass on, having won its stage
        std::string why;
        if (max || min) {
          // It takes the value only when strictly beyond the value passed on
          // and the members before it, and keeps it on a tie with those
          // after it: with everyone else at their least extreme request,
          // it must go beyond `strict` and at least as far as `tie`.
          const double inf = std::numeric_limits<double>::infinity();
          double strict = max ? before[k].lo : before[k].hi;
          std::string by = fmt::format("the value the stages before it pass on is never {} {}",
                                       max ? "below" : "above", strict);
          double tie = max ? -inf : inf;
          std::string tie_by;
          for (std::size_t j = 0; j < st.members.size(); ++j) {
            if (j == i) continue;
            const Interval o = range_of(st, j);
            const double least = max ? o.lo : o.hi;  // its least extreme request
            const std::string said = fmt::format("'{}', {} it in the stage, always asks for at {} {}",
                                                 st.members[j], j < i ? "before" : "after", max ? "least" : "most",
                                                 least);
            if (j < i && (max ? least > strict : least < strict)) {
              strict = least;
              by = said + " (a tie keeps the earlier)";
            }
            if (j > i && (max ? least > tie : least < tie)) {
              tie = least;
              tie_by = said;
            }
          }
          const double best = max ? r.hi : r.lo;  // its most extreme request
          if (max ? best <= strict : best >= strict)
            why = fmt::format("it can never win its {} stage: its requests lie in {}, and {}", max ? "MAX" : "MIN",
                              range_text(r, mv.unit), by);
          else if (max ? best < tie : best > tie)
            why = fmt::format("it can never win its {} stage: its requests lie in {}, and {}", max ? "MAX" : "MIN",
                              range_text(r, mv.unit), tie_by);
          if (max)
            w.lo = std::max({r.lo, strict, tie});
          else
            w.hi = std::min({r.hi, strict, tie});
        }
        // Having won, it must survive every later stage.
        for (std::size_t s = k + 1; why.empty() && s < stages.size(); ++s) {
          const ChainStage& later = stages[s];
          if (later.selector == "min" && !later.members.empty()) {
            double h = std::numeric_limits<double>::infinity();
            for (std::size_t j = 0; j < later.members.size(); ++j) h = std::min(h, range_of(later, j).hi);
            if (w.lo > h)
              why = fmt::format("the MIN stage {} after it ({}) always asks for at most {}, below the least it "
                                "can pass on ({})",
                                later.index, quoted_list(later.members), h, w.lo);
            w.hi = std::min(w.hi, h);
          } else if (later.selector == "max" && !later.members.empty()) {
            double g = -std::numeric_limits<double>::infinity();
            for (std::size_t j = 0; j < later.members.size(); ++j) g = std::max(g, range_of(later, j).lo);
            if (w.hi < g)
              why = fmt::format("the MAX stage {} after it ({}) always asks for at least {}, above the most it "
                                "can pass on ({})",
                                later.index, quoted_list(later.members), g, w.hi);
            w.lo = std::max(w.lo, g);
          } else if (later.selector == "clip" && later.lo && later.hi) {
            w.lo = std::clamp(w.lo, *later.lo, *later.hi);
            w.hi = std::clamp(w.hi, *later.lo, *later.hi);
          }
        }
        if (!why.empty())
          add(out, Severity::error, "unreachable", st.member_pointer(i),
              fmt::format("'{}' can never reach {}: {}", name, mv.name, why));
      }
    }
  }
}

// ---- unused-agent: declared, in no stage of its MV's network.
void check_unused_agent(const ChainFacts& f, const ChainLinearModel*, std::vector<Finding>& out) {
  for (const auto& a : f.agents) {
    const auto mv = std::find_if(f.mvs.begin(), f.mvs.end(), [&](const ChainMv& m) { return m.name == a.mv; });
    if (mv == f.mvs.end()) continue;
    const bool used = std::any_of(mv->stages.begin(), mv->stages.end(), [&](const ChainStage& st) {
      return std::find(st.members.begin(), st.members.end(), a.name) != st.members.end();
    });
    if (!used)
      add(out, Severity::warning, "unused-agent", a.pointer,
          fmt::format("'{}' drives {} but is in no stage of its network: its proposals are computed and never used",
                      a.name, a.mv));
  }
}

}  // namespace

const std::vector<ChainRule>& chain_rules() {
  static const std::vector<ChainRule> rules = {
      {"final-clip", "every MV's network ends in a clip within the plant's range", false, check_final_clip},
      {"selector-direction", "a MAX member asks for more MV as its constraint binds, a MIN member for less", false,
       check_selector_direction},
      {"gain-consistency", "the agents on one (MV, CV) pair imply one gain sign", false, check_gain_consistency},
      {"priority-order", "a safety agent's stage comes after every comfort or economics stage on its MV", false,
       check_priority_order},
      {"unreachable", "every element of a network can reach its MV", false, check_unreachable},
      {"unused-agent", "every agent is in a stage of its MV's network", false, check_unused_agent},
      {"gain-sign", "each agent's implied gain sign is the sign of G(0) from its MV to its CV", true, check_gain_sign},
      {"mv-moves-cv", "each agent's MV moves its CV: G(0) is not about zero", true, check_mv_moves_cv},
      {"rate-vs-tau", "each agent's rate_max lets it make its swing within its loop's settling time", true,
       check_rate_vs_tau},
  };
  return rules;
}

std::vector<Finding> check_chain(const ChainFacts& facts, const ChainLinearModel* model,
                                 const std::string& no_model_reason) {
  std::vector<Finding> out;
  if (!facts.has_network) {
    add(out, Severity::note, "network", facts.arbiter_pointer,
        fmt::format("{} is {} with no selector network: the network rules do not apply", facts.arbiter,
                    facts.controller ? "a controller" : "an orchestrator"));
    return out;
  }
  for (const auto& rule : chain_rules()) {
    if (rule.needs_model && (!model || !rule.check)) {
      out.push_back(Finding{Severity::note, std::string(rule.id), facts.architecture_pointer,
                            no_model_reason.empty()
                                ? fmt::format("needs the linear model: not checked ({})", rule.what)
                                : fmt::format("needs the linear model, which the plant does not give ({}): not "
                                              "checked ({})",
                                              no_model_reason, rule.what)});
      continue;
    }
    rule.check(facts, model, out);
  }
  return out;
}

std::string finding_line(const SourceMap& map, const Finding& f) {
  std::string where;
  if (const auto at = map.find(f.pointer)) {
    where = at->line > 0 ? fmt::format("{}:{}:{}: ", at->file, at->line, at->column) : at->file + ": ";
  }
  return fmt::format("{}{}: {}: {}", where, severity_name(f.severity), f.rule, f.message);
}

}  // namespace arcmas::design
