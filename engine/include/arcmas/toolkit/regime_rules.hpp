/**
 * @file regime_rules.hpp
 * @brief Regime classification of a supervisor snapshot by declared rules,
 *        and the table that maps each regime to orchestrator parameters.
 *
 * Plant-agnostic: every name (regimes, CVs, MVs, modes) and every threshold
 * comes from the specification, which an architecture writes in YAML:
 *
 * @code
 *   classification:
 *     regimes: [nominal, cold, ...]      # the declared regimes
 *     rules:                             # tried in order; the first that holds wins
 *       - regime: cold
 *         when: {all: [{cv: T, below: 5}, {mv: u2, above: 95}]}
 *     otherwise: nominal                 # when no rule holds
 *     table:                             # regime -> a value for every tunable
 *       nominal: {dwell_s: 60, k_trend_T: 100}
 * @endcode
 *
 * A condition is one of
 *  - {cv: NAME, above|below|rate_above|rate_below|abs_rate_above: x, ...}:
 *    the CV's value, or its rate [unit/min] from the snapshot; every
 *    comparison given must hold (strict inequalities);
 *  - {mv: NAME, above|below: x, switches_at_least: n}: the MV's last
 *    command [%] and the winner switches within the snapshot's window;
 *  - {some_agent: {cv|mv|name|selector: NAME, ..., mode: MODE}}: at least one
 *    agent matching every key given (mode compared as text);
 *  - {all: [conditions]}, {any: [conditions]}, {not: condition}.
 *
 * The same specification, as JSON, travels in an LLM supervisor's request
 * ("context"), so a stand-in backend can answer with the same rules and
 * table (RegimeRules::from_json).
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/context.hpp"
#include "arcmas/params.hpp"

namespace arcmas::sdk {

class RegimeRules {
 public:
  /** What classify() found: the regime, the rule that chose it (-1 for
   *  `otherwise`) and a sentence saying why. */
  struct Result {
    std::string regime;
    int rule{-1};
    std::string why;
  };
  /** A tunable's name and bounds, to check the table against. */
  struct Bound {
    std::string name;
    double min{0}, max{0};
  };

  /** Parse @p spec, found at dotted key @p at of the params; ParamError
   *  (keyed inside @p at) on anything wrong. @p cvs and @p mvs, when not
   *  empty, are the names a condition may use; every table row must give a
   *  value within bounds for each of @p tunables, and nothing else. */
  static RegimeRules parse(const nlohmann::json& spec, const std::string& at, const std::vector<std::string>& cvs,
                           const std::vector<std::string>& mvs, const std::vector<Bound>& tunables) {
    RegimeRules r;
    r.spec_ = spec;
    if (!spec.is_object()) throw ParamError(at, "expected {regimes, rules, otherwise, table}");
    for (const auto& [k, _] : spec.items())
      if (k != "regimes" && k != "rules" && k != "otherwise" && k != "table")
        throw ParamError(key(at, k), "unknown key '" + k + "'; expected regimes, rules, otherwise or table");
    const auto& regimes = member(spec, at, "regimes");
    if (!regimes.is_array() || regimes.empty()) throw ParamError(key(at, "regimes"), "expected a list of names");
    for (std::size_t i = 0; i < regimes.size(); ++i) {
      const std::string where = key(at, "regimes") + "." + std::to_string(i);
      if (!regimes[i].is_string() || regimes[i].get<std::string>().empty())
        throw ParamError(where, "expected a regime name");
      const std::string name = regimes[i].get<std::string>();
      if (r.known(name)) throw ParamError(where, "regime '" + name + "' is declared twice");
      r.regimes_.push_back(name);
    }
    const auto& rules = member(spec, at, "rules");
    if (!rules.is_array()) throw ParamError(key(at, "rules"), "expected a list of {regime, when}");
    for (std::size_t i = 0; i < rules.size(); ++i) {
      const std::string where = key(at, "rules") + "." + std::to_string(i);
      const auto& rule = rules[i];
      if (!rule.is_object() || rule.size() != 2 || !rule.contains("regime") || !rule.contains("when"))
        throw ParamError(where, "a rule is {regime: NAME, when: CONDITION}");
      r.rules_.push_back({r.regime_name(rule.at("regime"), key(where, "regime")),
                          Condition::parse(rule.at("when"), key(where, "when"), cvs, mvs)});
    }
    r.otherwise_ = r.regime_name(member(spec, at, "otherwise"), key(at, "otherwise"));
    const auto& table = member(spec, at, "table");
    if (!table.is_object()) throw ParamError(key(at, "table"), "expected {regime: {tunable: value}}");
    for (const auto& name : r.regimes_)
      if (!table.contains(name)) throw ParamError(key(at, "table"), "no parameters for regime '" + name + "'");
    for (const auto& [name, row] : table.items()) {
      const std::string where = key(at, "table") + "." + name;
      if (!r.known(name)) throw ParamError(where, "'" + name + "' is not a declared regime; expected one of " + r.joined());
      if (!row.is_object()) throw ParamError(where, "expected {tunable: value}");
      for (const auto& [t, v] : row.items()) {
        const Bound* b = nullptr;
        for (const auto& x : tunables)
          if (x.name == t) b = &x;
        if (!b) {
          std::string names;
          for (const auto& x : tunables) names += (names.empty() ? "" : ", ") + x.name;
          throw ParamError(key(where, t), "unknown tunable '" + t + "'; the orchestrator has " + names);
        }
        if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < b->min || v.get<double>() > b->max)
          throw ParamError(key(where, t), "expected a number in [" + num(b->min) + ", " + num(b->max) + "], got " + v.dump());
      }
      for (const auto& x : tunables)
        if (!row.contains(x.name)) throw ParamError(where, "no value for tunable '" + x.name + "'");
    }
    r.table_ = table;
    return r;
  }

  /** The same without names or bounds to check against (a stand-in reading
   *  a request): std::runtime_error on anything wrong. */
  static RegimeRules from_json(const nlohmann::json& spec) { return parse(spec, "classification", {}, {}, bounds_of(spec)); }

  /** Classify @p snapshot (schemas/supervisor_snapshot.schema.json). */
  Result classify(const nlohmann::json& snapshot) const {
    for (std::size_t i = 0; i < rules_.size(); ++i) {
      std::string why;
      if (rules_[i].when.holds(snapshot, why))
        return {rules_[i].regime, static_cast<int>(i),
                "rule " + std::to_string(i + 1) + " (" + rules_[i].regime + "): " + why};
    }
    return {otherwise_, -1, "no rule holds: " + otherwise_};
  }
  /** The table's parameters of @p regime ({tunable: value}). */
  const nlohmann::json& parameters(const std::string& regime) const { return table_.at(regime); }
  const std::vector<std::string>& regimes() const { return regimes_; }
  /** The specification as it was given. */
  const nlohmann::json& spec() const { return spec_; }

 private:
  class Condition {
   public:
    static Condition parse(const nlohmann::json& j, const std::string& at, const std::vector<std::string>& cvs,
                           const std::vector<std::string>& mvs) {
      Condition c;
      if (!j.is_object() || j.empty()) throw ParamError(at, "expected a condition (cv, mv, some_agent, all, any or not)");
      if (j.contains("all") || j.contains("any")) {
        const std::string op = j.contains("all") ? "all" : "any";
        if (j.size() != 1) throw ParamError(at, "'" + op + "' takes no other keys");
        const auto& list = j.at(op);
        if (!list.is_array() || list.empty()) throw ParamError(key(at, op), "expected a non-empty list of conditions");
        c.kind_ = op == "all" ? Kind::all : Kind::any;
        for (std::size_t i = 0; i < list.size(); ++i)
          c.children_.push_back(parse(list[i], key(at, op) + "." + std::to_string(i), cvs, mvs));
      } else if (j.contains("not")) {
        if (j.size() != 1) throw ParamError(at, "'not' takes no other keys");
        c.kind_ = Kind::negation;
        c.children_.push_back(parse(j.at("not"), key(at, "not"), cvs, mvs));
      } else if (j.contains("some_agent")) {
        if (j.size() != 1) throw ParamError(at, "'some_agent' takes no other keys");
        c.kind_ = Kind::agent;
        const auto& m = j.at("some_agent");
        if (!m.is_object() || m.empty()) throw ParamError(key(at, "some_agent"), "expected {cv|mv|name|selector|mode: NAME}");
        for (const auto& [k, v] : m.items()) {
          if (k != "cv" && k != "mv" && k != "name" && k != "selector" && k != "mode")
            throw ParamError(key(key(at, "some_agent"), k), "unknown key '" + k + "'; expected cv, mv, name, selector or mode");
          if (!v.is_string()) throw ParamError(key(key(at, "some_agent"), k), "expected a name");
          c.match_.emplace_back(k, v.get<std::string>());
        }
      } else if (j.contains("cv") || j.contains("mv")) {
        const bool cv = j.contains("cv");
        if (j.contains("cv") && j.contains("mv")) throw ParamError(at, "a condition is on one cv or one mv, not both");
        c.kind_ = cv ? Kind::cv : Kind::mv;
        const std::string what = cv ? "cv" : "mv";
        if (!j.at(what).is_string()) throw ParamError(key(at, what), "expected a name");
        c.name_ = j.at(what).get<std::string>();
        const auto& names = cv ? cvs : mvs;
        if (!names.empty() && std::find(names.begin(), names.end(), c.name_) == names.end()) {
          std::string known;
          for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
          throw ParamError(key(at, what), "unknown " + what + " '" + c.name_ + "'; expected one of " + known);
        }
        const std::vector<std::string> allowed =
            cv ? std::vector<std::string>{"above", "below", "rate_above", "rate_below", "abs_rate_above"}
               : std::vector<std::string>{"above", "below", "switches_at_least"};
        for (const auto& [k, v] : j.items()) {
          if (k == what) continue;
          if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
            std::string list;
            for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
            throw ParamError(key(at, k), "unknown comparison '" + k + "'; expected " + list);
          }
          if (!v.is_number() || !std::isfinite(v.get<double>())) throw ParamError(key(at, k), "expected a number");
          c.tests_.emplace_back(k, v.get<double>());
        }
        if (c.tests_.empty()) throw ParamError(at, "a condition on a " + what + " needs at least one comparison");
      } else {
        throw ParamError(at, "expected a condition (cv, mv, some_agent, all, any or not)");
      }
      return c;
    }

    /** Whether it holds on @p s; @p why gets the facts that made it hold. */
    bool holds(const nlohmann::json& s, std::string& why) const {
      switch (kind_) {
        case Kind::all: {
          std::string all;
          for (const auto& c : children_) {
            std::string w;
            if (!c.holds(s, w)) return false;
            all += (all.empty() ? "" : " and ") + w;
          }
          why = all;
          return true;
        }
        case Kind::any:
          for (const auto& c : children_)
            if (c.holds(s, why)) return true;
          return false;
        case Kind::negation: {
          std::string w;
          if (children_[0].holds(s, w)) return false;
          why = "not (" + w + ")";
          if (w.empty()) why = "a condition does not hold";
          return true;
        }
        case Kind::agent: {
          const nlohmann::json agents = s.value("agents", nlohmann::json::array());
          for (const auto& a : agents) {
            bool ok = true;
            for (const auto& [k, v] : match_) {
              const auto it = a.find(k);
              const std::string have = it == a.end() ? "" : it->is_string() ? it->get<std::string>()
                                                                            : it->dump();
              if (have != v) ok = false;
            }
            if (ok) {
              why = "agent " + a.value("name", std::string("?"));
              for (const auto& [k, v] : match_) why += " " + k + "=" + v;
              return true;
            }
          }
          return false;
        }
        case Kind::cv:
        case Kind::mv: {
          const nlohmann::json group = s.value(kind_ == Kind::cv ? "cvs" : "mvs", nlohmann::json::object());
          if (!group.contains(name_)) return false;
          const auto& e = group.at(name_);
          std::string facts;
          for (const auto& [k, x] : tests_) {
            double v = 0;
            std::string label = name_;
            bool ok = false;
            if (k == "above" || k == "below") {
              v = e.value("value", 0.0);
              ok = k == "above" ? v > x : v < x;
            } else if (k == "rate_above" || k == "rate_below") {
              v = e.value("rate_per_min", 0.0);
              label += " rate";
              ok = k == "rate_above" ? v > x : v < x;
            } else if (k == "abs_rate_above") {
              v = std::fabs(e.value("rate_per_min", 0.0));
              label = "|" + name_ + " rate|";
              ok = v > x;
            } else {  // switches_at_least
              v = e.value("winner_switches", 0.0);
              label += " winner switches";
              ok = v >= x;
            }
            if (!ok) return false;
            const char* op = k == "switches_at_least" ? ">=" : (k == "below" || k == "rate_below") ? "<"
                                                                                                   : ">";
            facts += (facts.empty() ? "" : ", ") + label + " " + num(v) + " " + op + " " + num(x);
          }
          why = facts;
          return true;
        }
      }
      return false;
    }

   private:
    enum class Kind { all,
                      any,
                      negation,
                      agent,
                      cv,
                      mv };
    Kind kind_{Kind::all};
    std::vector<Condition> children_;
    std::string name_;
    std::vector<std::pair<std::string, double>> tests_;
    std::vector<std::pair<std::string, std::string>> match_;
  };

  struct Rule {
    std::string regime;
    Condition when;
  };

  /** @p x with four significant digits (printf's %.4g). */
  static std::string num(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", x);
    return buf;
  }
  static std::string key(const std::string& at, const std::string& k) { return at.empty() ? k : at + "." + k; }
  static const nlohmann::json& member(const nlohmann::json& spec, const std::string& at, const std::string& k) {
    if (!spec.contains(k)) throw ParamError(key(at, k), "missing required key '" + k + "'");
    return spec.at(k);
  }
  /** Bounds wide enough for any finite value, for every tunable the table
   *  names (from_json checks the structure, not the values' range). */
  static std::vector<Bound> bounds_of(const nlohmann::json& spec) {
    std::vector<Bound> out;
    if (!spec.is_object() || !spec.contains("table") || !spec.at("table").is_object()) return out;
    for (const auto& [_, row] : spec.at("table").items()) {
      if (!row.is_object()) continue;
      for (const auto& [t, v] : row.items()) {
        bool seen = false;
        for (const auto& b : out) seen = seen || b.name == t;
        if (!seen) out.push_back({t, -HUGE_VAL, HUGE_VAL});
      }
      break;  // the first row names them; the others must name the same
    }
    return out;
  }
  bool known(const std::string& name) const {
    return std::find(regimes_.begin(), regimes_.end(), name) != regimes_.end();
  }
  std::string joined() const {
    std::string s;
    for (const auto& n : regimes_) s += (s.empty() ? "" : ", ") + n;
    return s;
  }
  std::string regime_name(const nlohmann::json& v, const std::string& at) const {
    if (!v.is_string() || !known(v.get<std::string>()))
      throw ParamError(at, "expected one of the declared regimes (" + joined() + "), got " + v.dump());
    return v.get<std::string>();
  }

  nlohmann::json spec_;
  std::vector<std::string> regimes_;
  std::vector<Rule> rules_;
  std::string otherwise_;
  nlohmann::json table_;
};

/** A supervisor's rules and table from its params' "classification",
 *  checked against its context's CVs, MVs and tunables (ParamError keyed in
 *  the params). */
inline RegimeRules read_regime_rules(const Params& params, const Context& context) {
  std::vector<RegimeRules::Bound> bounds;
  for (const auto& t : context.tunables()) bounds.push_back({t.name, t.min, t.max});
  if (!params.has("classification")) throw ParamError(params.path("classification"), "missing required parameter");
  return RegimeRules::parse(params.raw().at("classification"), params.path("classification"), context.cvs(),
                            context.mvs(), bounds);
}

}  // namespace arcmas::sdk
