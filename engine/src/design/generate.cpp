#include "design/generate.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arcmas/schema_defaults.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/schema_dir.hpp"
#include "design/interaction.hpp"
#include "design/names.hpp"
#include "design/plant_analysis.hpp"

namespace arcmas::design {

namespace {

using nlohmann::json;

// A relative gain below this is negative, not a rounding error about zero.
constexpr double kNegativeRga = -1e-9;

const std::vector<std::string> kPriorities = {"economics", "comfort", "safety"};

// The shortest text that reads back as @p v (no "-0").
std::string number(double v) { return fmt::format("{}", v == 0.0 ? 0.0 : v); }
std::string g6(double v) { return fmt::format("{:.6g}", v == 0.0 ? 0.0 : v); }

// A YAML scalar for @p s: plain where that reads back as the same string.
std::string scalar(const std::string& s) {
  static const std::regex plain("^[A-Za-z_][A-Za-z0-9_.-]*$");
  static const std::set<std::string> words = {"true", "false", "null", "yes", "no", "on", "off", "y", "n"};
  std::string lower = s;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (std::regex_match(s, plain) && words.count(lower) == 0) return s;
  return json(s).dump();
}

// A duration as the spec wrote it: a number of seconds or a string with its unit.
std::string duration_text(const json& v) { return v.is_number() ? number(v.get<double>()) + " s" : scalar(v.get<std::string>()); }

std::string unit_or_one(const std::string& u) { return u.empty() || u == "-" ? "1" : u; }
std::string per(const std::string& num, const std::string& den) { return unit_or_one(num) + "/" + unit_or_one(den); }

struct Digits {
  bool given{false};
  bool significant{true};
  int n{0};
};

Digits read_digits(const json& rounding, const char* key) {
  Digits d;
  if (!rounding.is_object() || !rounding.contains(key)) return d;
  const json& r = rounding.at(key);
  d.given = true;
  d.significant = r.contains("significant");
  d.n = (d.significant ? r.at("significant") : r.at("decimals")).get<int>();
  return d;
}

double rounded(double v, const Digits& d) { return d.given ? round_to(v, d.n, d.significant) : v; }

std::string rounding_note(const Digits& d) {
  if (!d.given) return "not rounded";
  if (d.significant) return fmt::format("rounded to {} significant digit{}", d.n, d.n == 1 ? "" : "s");
  return fmt::format("rounded to {} decimal{}", d.n, d.n == 1 ? "" : "s");
}

struct Mv {
  std::string name, label, init, unit;
  bool direct{false};
  double min{0.0}, max{100.0};
  bool range_given{false};
  std::string ptr;
};

struct Loop {
  std::string name, cv, sp, direction, priority, mv, unit, ptr;
  bool mv_given{false};
  json spec;  // the constraint as written, for its overrides
  const PairAnalysis* pair{nullptr};
  std::string selector;  // "min" or "max": what the MV's chain does with this agent
  double Kc{0.0}, Ti{0.0};
  std::string Kc_text, Ti_text, Kc_note, Ti_note;
};

std::string header(const std::string& spec_name, const std::string& design, const std::string& what,
                   const std::string& point) {
  return fmt::format(
      "# {}\n"
      "# Written by `arcmas design generate` from the design spec {} (design {}),\n"
      "# the plant analysed at: {}.\n"
      "# Regenerate it rather than edit it; each number says where it came from.\n",
      what, spec_name, design, point);
}

// The prompt templates B's agents fill in: the system message describes the
// plant in the spec's words (its MVs, CVs and units); identity and state are
// filled from each agent's parameters and from every poll.
std::string system_prompt(const std::vector<Mv>& mvs, const std::vector<Loop>& loops,
                          const std::vector<StateDescription>& states) {
  std::vector<std::string> cvs, acts, effects;
  std::set<std::string> seen;
  for (const auto& l : loops)
    if (seen.insert(l.cv).second) {
      const auto it = std::find_if(states.begin(), states.end(), [&](const auto& s) { return s.name == l.cv; });
      cvs.push_back(it == states.end() || it->unit.empty() ? l.cv : fmt::format("{} in {}", l.cv, it->unit));
    }
  for (const auto& m : mvs) {
    acts.push_back(fmt::format("the {} ({}, {} to {} {})", m.label, m.name, number(m.min), number(m.max), m.unit));
    std::vector<std::string> raises, lowers;
    std::set<std::string> done;
    for (const auto& l : loops)
      if (l.mv == m.name && l.pair && done.insert(l.cv).second) (l.pair->model.Kp > 0 ? raises : lowers).push_back(l.cv);
    std::string e = fmt::format("More {}", m.label);
    if (!raises.empty()) e += fmt::format(" raises {}", fmt::join(raises, " and "));
    if (!raises.empty() && !lowers.empty()) e += " and";
    if (!lowers.empty()) e += fmt::format(" lowers {}", fmt::join(lowers, " and "));
    if (raises.empty() && lowers.empty()) e += " serves no constraint here";
    effects.push_back(e + ".");
  }
  return fmt::format(
      "You are one of several operator agents that together keep a process within its limits.\n\n"
      "PLANT\n"
      "The measurements the agents guard: {}. The actuators: {}. {}\n\n"
      "YOUR ROLE\n"
      "Each agent guards exactly one constraint on one measurement and requests a value for exactly one actuator. "
      "You do not set the actuator. A separate orchestrator combines the requests of all agents through a fixed "
      "priority chain of MIN and MAX selectors, so your request only takes effect while your constraint is the one "
      "that binds.\n\n"
      "BINDING DIRECTION\n"
      "Your identity message gives u_idle, the request that leaves the actuator to the other agents, and u_saturate, "
      "your strongest request. If u_saturate is above u_idle, push the MV up when your constraint is violated; if it "
      "is below, push it down.\n\n"
      "REGIMES\n"
      "v is the signed distance from your setpoint, positive on the unsafe side; PB is your proportional band.\n"
      "- IDLE (v < -PB/2): the constraint holds with margin; the request is u_idle.\n"
      "- ACTIVE (-PB/2 <= v <= PB/2): close to the limit; the request is u_idle + intensity/100 * (u_saturate - "
      "u_idle).\n"
      "- SATURATED (v > PB/2): clearly violated; the request is u_saturate.\n"
      "You choose only the mode and, for ACTIVE, an intensity: a whole number from 0 to 100. The agent's code turns "
      "the mode into the numeric request, adds its memory term, limits how fast the request may change and clips "
      "it; never compute an actuator value yourself. A simple rule gives a recommended mode and a linear intensity "
      "at each poll; they are good defaults.\n\n"
      "MEMORY\n"
      "The code integrates the violation over time (e_int) and adds the resulting term u_extra to every request; "
      "it is already included, so do not compensate for a lasting offset yourself.\n\n"
      "RECENT HISTORY\n"
      "The state message lists the last polls, oldest first (I = IDLE, A = ACTIVE, S = SATURATED, '-' = no valid "
      "answer, '?' = the current poll). oscillating: true means the loop keeps switching regimes; then prefer "
      "ACTIVE with an intensity of about 50.\n\n"
      "ANSWER FORMAT\n"
      "Reply with a single JSON object and nothing else:\n"
      "{{\"mode\": \"IDLE\" | \"ACTIVE\" | \"SATURATED\", \"intensity\": <whole number from 0 to 100>, "
      "\"rationale\": \"<one sentence, at most 80 characters>\"}}\n",
      fmt::join(cvs, ", "), fmt::join(acts, ", "), fmt::join(effects, " "));
}

const char* kIdentityPrompt =
    "AGENT IDENTITY\n"
    "  name              : {{name}}\n"
    "  controlled CV     : {{cv}}{{#unit}} [{{unit}}]{{/unit}}\n"
    "  manipulated MV    : {{mv_label}}\n"
    "  setpoint          : {{sp}} {{unit}}\n"
    "  constraint        : {{cv}} {{relation}} {{sp}} {{unit}}  (safe side; satisfied by a {{satisfied_by}} MV)\n"
    "  binding direction : push MV {{push}} when violated\n"
    "  PB                : {{pb}} {{unit}}\n"
    "  u_idle            : {{u_idle}}\n"
    "  u_saturate        : {{u_saturate}}\n"
    "Answer every state message that follows with one JSON object as specified.\n";

const char* kStatePrompt =
    "CURRENT STATE  (t = {{t}} s)\n"
    "  measurement = {{y:.4g}} {{unit}}\n"
    "  setpoint    = {{sp:.4g}} {{unit}}\n"
    "  v           = {{v:+.4g}} {{unit}} (positive = unsafe side), trend = {{trend:+.4g}} {{unit}}/min\n"
    "  zone        : |v| = {{abs_v:.4g}} vs PB/2 = {{half_pb:.4g}}, {{zone}} (linear alpha = {{alpha:.4f}}, "
    "intensity {{alpha_pct}})\n"
    "  recommended mode (from rule)  : {{recommended_mode}}\n"
    "  previous u_request  = {{prev_request:.4g}}\n"
    "  applied MV          = {{applied_mv:.4g}}\n"
    "\n"
    "MEMORY\n"
    "  binding duration  : {{binding_s:.0f}} s continuous on the unsafe side\n"
    "  integrated drift  : e_int = {{e_int:.4g}} {{unit}}*s\n"
    "  u_extra applied  : {{u_extra:+.4g}}  (already added; Ti = {{Ti}} s)\n"
    "{{^lever_b}}\n"
    "  (the integral memory is switched off for this agent)\n"
    "{{/lever_b}}\n"
    "\n"
    "RECENT HISTORY  (last {{history_size}} polls)\n"
    "  recommended modes : {{recommended_modes}}\n"
    "  answered modes    : {{answered_modes}}\n"
    "  measurements      : {{measurements}}\n"
    "  peak-to-peak: {{peak_to_peak:.4g}} {{unit}}     mode flips: {{flips}}\n"
    "  oscillating: {{oscillating}}\n"
    "\n"
    "Reply with one JSON object {\"mode\", \"intensity\", \"rationale\"} and nothing else. The rule recommends "
    "{{recommended_mode}} (intensity {{alpha_pct}}); keep to it unless the memory or the history gives you a clear "
    "reason not to.\n";

}  // namespace

const char* selector_for(bool lower_limit, double Kp) {
  // A lower limit on a CV the MV raises, or an upper limit on one it lowers, needs the MV up: MAX.
  return lower_limit == (Kp > 0) ? "max" : "min";
}

double round_to(double v, int digits, bool significant) {
  // Through the decimal text, so that the number written reads back as the one rounded.
  const std::string text = significant ? fmt::format("{:.{}e}", v, digits - 1) : fmt::format("{:.{}f}", v, digits);
  return std::stod(text);
}

std::vector<std::pair<std::string, std::string>> spec_priorities(const std::filesystem::path& spec) {
  const Document doc = load_yaml_file(spec);
  validate_against(doc, load_schema_file(schema_dir() / "design.schema.json"));
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& c : doc.json.at("constraints"))
    out.emplace_back(c.at("name").get<std::string>(), c.at("priority").get<std::string>());
  return out;
}

const std::vector<std::string>& generated_file_names() {
  static const std::vector<std::string> names = {"validation_swap.yaml", "rule_mas.yaml", "llm_mas_b.yaml",
                                                 "prompts/operator_system.txt", "prompts/operator_identity.txt",
                                                 "prompts/operator_state.txt"};
  return names;
}

Generation generate_architectures(const std::filesystem::path& spec_path) {
  Document doc = load_yaml_file(spec_path);
  const json schema = load_schema_file(schema_dir() / "design.schema.json");
  validate_against(doc, schema);
  sdk::fill_defaults(doc.json, schema);
  const json& spec = doc.json;
  auto error_at = [&](const std::string& pointer, const std::string& message) {
    return ConfigError(locate(doc.map, pointer, message));
  };
  auto where = [&](const std::string& pointer) {
    const auto loc = doc.map.find(pointer);
    return loc && loc->line > 0 ? fmt::format("{}:{}:{}: ", loc->file, loc->line, loc->column) : std::string{};
  };

  const std::string design = spec.at("design").get<std::string>();
  const std::filesystem::path scenario = resolve_relative(doc, "/scenario", spec.at("scenario").get<std::string>());
  TauCRule rule;
  try {
    const json& t = spec.at("tau_c");
    rule = TauCRule::parse(t.is_number() ? number(t.get<double>()) : t.get<std::string>());
  } catch (const std::invalid_argument& e) {
    throw error_at("/tau_c", e.what());
  }

  // The plant's names, from its initial state: every name of the spec is
  // checked against them before anything is solved.
  const OperatingPoint start = OperatingPoint::of_scenario(scenario, {});
  std::vector<std::string> inputs, states, disturbances;
  for (const auto& u : start.inputs()) inputs.push_back(u.name);
  for (const auto& s : start.states()) states.push_back(s.name);
  for (const auto& d : start.disturbances()) disturbances.push_back(d.name);

  std::vector<HeldValue> held;
  if (spec.contains("at"))
    for (const auto& [key, value] : spec.at("at").items()) {
      if (index_in(inputs, key) == inputs.size() && index_in(disturbances, key) == disturbances.size())
        throw error_at(child_pointer("/at", key),
                       fmt::format("'{}' is neither an input nor a disturbance of plant '{}' (inputs: {}; "
                                   "disturbances: {})",
                                   key, start.plugin(), fmt::join(inputs, ", "), fmt::join(disturbances, ", ")));
      held.push_back({key, value.get<double>()});
    }

  std::vector<Mv> mvs;
  std::vector<std::string> mv_names;
  for (std::size_t i = 0; i < spec.at("mvs").size(); ++i) {
    const json& m = spec.at("mvs").at(i);
    Mv mv;
    mv.ptr = "/mvs/" + std::to_string(i);
    mv.name = m.at("name").get<std::string>();
    mv.label = m.at("label").get<std::string>();
    mv.init = m.value("init", "");
    mv.direct = m.value("direct", false);
    const std::size_t k = index_in(inputs, mv.name);
    if (k == inputs.size())
      throw error_at(mv.ptr + "/name", fmt::format("plant '{}' has no input '{}'; its inputs: {}", start.plugin(),
                                                   mv.name, fmt::join(inputs, ", ")));
    if (index_in(mv_names, mv.name) < mv_names.size())
      throw error_at(mv.ptr + "/name", fmt::format("MV '{}' is listed twice", mv.name));
    if (mv.direct == !mv.init.empty())
      throw error_at(mv.ptr, fmt::format("MV '{}' needs one first stage: init (a schedule) or direct: true",
                                         mv.name));
    const InputInfo& info = start.input_infos().at(k);
    mv.unit = info.signal.unit;
    mv.min = info.min;
    mv.max = info.max;
    mv.range_given = info.range_given;
    mvs.push_back(mv);
    mv_names.push_back(mv.name);
  }

  std::vector<Loop> loops;
  std::vector<std::string> cvs, names;
  for (std::size_t i = 0; i < spec.at("constraints").size(); ++i) {
    const json& c = spec.at("constraints").at(i);
    Loop l;
    l.spec = c;
    l.ptr = "/constraints/" + std::to_string(i);
    l.name = c.at("name").get<std::string>();
    l.cv = c.at("cv").get<std::string>();
    l.sp = c.at("sp").get<std::string>();
    l.direction = c.at("direction").get<std::string>();
    l.priority = c.at("priority").get<std::string>();
    if (index_in(names, l.name) < names.size())
      throw error_at(l.ptr + "/name", fmt::format("constraint '{}' is named twice; each names its own agent", l.name));
    names.push_back(l.name);
    const std::size_t s = index_in(states, l.cv);
    if (s == states.size())
      throw error_at(l.ptr + "/cv", fmt::format("unknown CV '{}'; the CVs are states of plant '{}': {}", l.cv,
                                                start.plugin(), fmt::join(states, ", ")));
    l.unit = start.state_descriptions().at(s).unit;
    if (c.contains("mv")) {
      l.mv = c.at("mv").get<std::string>();
      l.mv_given = true;
      if (index_in(mv_names, l.mv) == mv_names.size())
        throw error_at(l.ptr + "/mv",
                       index_in(inputs, l.mv) == inputs.size()
                           ? fmt::format("plant '{}' has no input '{}'; its inputs: {}", start.plugin(), l.mv,
                                         fmt::join(inputs, ", "))
                           : fmt::format("'{}' is not among the spec's mvs ({}); list it there with its label and "
                                         "first stage",
                                         l.mv, fmt::join(mv_names, ", ")));
    }
    if (index_in(cvs, l.cv) == cvs.size()) cvs.push_back(l.cv);
    loops.push_back(std::move(l));
  }

  auto analyse = [&](const std::vector<PairRequest>& pairs) {
    AnalysisRequest req;
    req.scenario = scenario;
    req.at = held;
    req.pairs = pairs;
    req.cvs = cvs;
    req.rule = rule;
    try {
      return analyse_plant(req);
    } catch (const ConfigError& e) {
      throw error_at(spec.contains("at") ? "/at" : "/scenario", e.what());
    }
  };

  // G(0) of the spec's CVs (rows) and MVs (columns): the RGA pairs what the
  // spec leaves open and judges what it gives.
  const PlantAnalysis plant = analyse({});
  Eigen::MatrixXd G(static_cast<Eigen::Index>(cvs.size()), static_cast<Eigen::Index>(mvs.size()));
  for (std::size_t r = 0; r < cvs.size(); ++r)
    for (std::size_t c = 0; c < mvs.size(); ++c)
      G(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
          plant.gain(static_cast<Eigen::Index>(index_in(plant.model.outputs, cvs[r])),
                     static_cast<Eigen::Index>(index_in(plant.model.inputs, mvs[c].name)));
  if (gain_rank(G) < std::min(G.rows(), G.cols()))
    throw error_at(spec.contains("at") ? "/at" : "/scenario",
                   fmt::format("G(0) of the CVs ({}) and MVs ({}) is singular (rank {} of {}) at {}: an MV moves no "
                               "CV at steady state, or two act alike; no pairing or tuning can be had here",
                               fmt::join(cvs, ", "), fmt::join(mv_names, ", "), gain_rank(G),
                               std::min(G.rows(), G.cols()), plant.point.text()));
  const Eigen::MatrixXd rga = relative_gain_array(G);
  auto rga_of = [&](const std::string& cv, const std::string& mv) {
    return rga(static_cast<Eigen::Index>(index_in(cvs, cv)), static_cast<Eigen::Index>(index_in(mv_names, mv)));
  };

  Generation out;
  for (auto& l : loops) {
    if (!l.mv_given) {
      std::optional<std::size_t> best;
      for (std::size_t c = 0; c < mvs.size(); ++c) {
        const bool taken = mvs[c].direct && std::any_of(loops.begin(), loops.end(), [&](const Loop& o) {
                             return &o != &l && o.mv == mvs[c].name;
                           });
        if (taken) continue;
        if (!best || rga_of(l.cv, mvs[c].name) > rga_of(l.cv, mvs[*best].name)) best = c;
      }
      if (!best || rga_of(l.cv, mvs[*best].name) <= 0.0)
        throw error_at(l.ptr, fmt::format("no MV of the spec has a positive relative gain on {}; give the "
                                          "constraint its mv",
                                          l.cv));
      l.mv = mvs[*best].name;
    }
    const double lambda = rga_of(l.cv, l.mv);
    if (lambda < kNegativeRga)
      out.warnings.push_back(fmt::format(
          "{}warning: {}: the pair {}:{} has a negative relative gain ({}): closing the other loops reverses its "
          "gain's sign; pair {} with another MV",
          where(l.ptr + (l.mv_given ? "/mv" : "")), pointer_to_key(l.ptr), l.mv, l.cv, g6(lambda), l.cv));
  }
  for (const auto& m : mvs)
    if (m.direct) {
      int n = 0;
      for (const auto& l : loops)
        if (l.mv == m.name && ++n > 1)
          throw error_at(l.ptr + (l.mv_given ? "/mv" : ""),
                         fmt::format("MV '{}' is direct (split-parallel): one constraint drives it, and '{}' would "
                                     "be a second",
                                     m.name, l.name));
    }

  // The pairs' models and SIMC settings.
  std::vector<PairRequest> pairs;
  for (const auto& l : loops)
    if (std::none_of(pairs.begin(), pairs.end(), [&](const auto& p) { return p.mv == l.mv && p.cv == l.cv; }))
      pairs.push_back({l.mv, l.cv});
  const PlantAnalysis tuned = analyse(pairs);
  const std::string point = tuned.point.text();

  const Digits kc_default = read_digits(spec.value("round", json::object()), "Kc");
  const Digits ti_default = read_digits(spec.value("round", json::object()), "Ti");
  for (auto& l : loops) {
    for (const auto& p : tuned.pairs)
      if (p.mv == l.mv && p.cv == l.cv) l.pair = &p;
    const PairAnalysis& p = *l.pair;
    const Mv& mv = mvs[index_in(mv_names, l.mv)];
    l.selector = selector_for(l.direction == "lower", p.model.Kp);
    const json rounding = l.spec.value("round", json::object());
    const Digits kc_digits = rounding.contains("Kc") ? read_digits(rounding, "Kc") : kc_default;
    const Digits ti_digits = rounding.contains("Ti") ? read_digits(rounding, "Ti") : ti_default;
    const std::string model = fmt::format("Kp {} {}, tau {} s, theta {} s, rule {}", g6(p.model.Kp),
                                          per(l.unit, mv.unit), g6(p.model.tau), g6(p.model.theta), rule.text());
    if (l.spec.contains("Kc")) {
      l.Kc = l.spec.at("Kc").get<double>();
      l.Kc_text = number(l.Kc);
      l.Kc_note = fmt::format("the spec's Kc for {} (SIMC gives {})", l.name, g6(p.pi.Kc));
    } else {
      l.Kc = rounded(p.pi.Kc, kc_digits);
      l.Kc_text = number(l.Kc);
      l.Kc_note = fmt::format("SIMC: {}: Kc {} {}; {}", model, g6(p.pi.Kc), per(mv.unit, l.unit),
                              rounding_note(kc_digits));
    }
    if (l.spec.contains("Ti")) {
      l.Ti_text = duration_text(l.spec.at("Ti"));
      l.Ti_note = fmt::format("the spec's Ti for {} (SIMC gives {} s)", l.name, g6(p.pi.Ti));
    } else {
      l.Ti = rounded(p.pi.Ti, ti_digits);
      l.Ti_text = number(l.Ti) + " s";
      l.Ti_note = fmt::format("SIMC: Ti = min(tau, 4 (tau_c + theta)) = {} s, tau_c {} s; {}", g6(p.pi.Ti),
                              g6(p.pi.tau_c), rounding_note(ti_digits));
    }
  }

  // The chains, one per MV: its first stage, the stages by priority, the clip.
  struct Stage {
    std::string selector, priority;
    std::vector<const Loop*> agents;
  };
  std::map<std::string, std::vector<Stage>> chains;
  for (const auto& m : mvs) {
    auto& stages = chains[m.name];
    if (m.direct) continue;
    for (const auto& prio : kPriorities)
      for (const auto& l : loops) {
        if (l.mv != m.name || l.priority != prio) continue;
        auto it = std::find_if(stages.begin(), stages.end(),
                               [&](const Stage& s) { return s.priority == prio && s.selector == l.selector; });
        if (it == stages.end()) stages.push_back({l.selector, prio, {&l}});
        else it->agents.push_back(&l);
      }
  }
  for (const auto& m : mvs) {
    if (!m.range_given)
      out.warnings.push_back(fmt::format("{}warning: mvs: plant '{}' declares no range for '{}'; the clip is the "
                                         "assumed 0..100",
                                         where(m.ptr), start.plugin(), m.name));
    if (std::none_of(loops.begin(), loops.end(), [&](const Loop& l) { return l.mv == m.name; }))
      out.warnings.push_back(fmt::format("{}warning: mvs: no constraint acts on '{}'; its chain is its first "
                                         "stage and the clip",
                                         where(m.ptr), m.name));
  }

  auto relation = [](const Loop& l) { return l.direction == "lower" ? ">=" : "<="; };
  auto chain_text = [&](bool rate_limit, double rate) {
    std::string s = "orchestrator:\n  plugin: selector_chain\n  period: sample\n  params:\n    mvs:\n"
                    "      # lowest priority first; each stage acts on the running value, the last one wins\n";
    for (const auto& m : mvs) {
      s += fmt::format("      {}:  # the {}\n", scalar(m.name), m.label);
      if (m.direct) {
        const auto it = std::find_if(loops.begin(), loops.end(), [&](const Loop& l) { return l.mv == m.name; });
        if (it != loops.end())
          s += fmt::format("        - direct: {}  # split-parallel: {} {} {}\n", it->name, it->cv, relation(*it), it->sp);
      } else {
        s += fmt::format("        - init: {}  # the spec's first stage\n", scalar(m.init));
      }
      for (const auto& st : chains[m.name]) {
        std::vector<std::string> agents, why;
        for (const Loop* l : st.agents) {
          agents.push_back(l->name);
          why.push_back(fmt::format("{} {} {}", l->cv, relation(*l), l->sp));
        }
        const bool raises = st.agents.front()->pair->model.Kp > 0;
        s += fmt::format("        - {}: [{}]  # {}: {}; {} {} {}, so {}\n", st.selector, fmt::join(agents, ", "),
                         st.priority, fmt::join(why, ", "), m.name, raises ? "raises" : "lowers",
                         st.agents.front()->cv, st.selector == "max" ? "MAX (push up)" : "MIN (push down)");
      }
      s += fmt::format("        - clip: [{}, {}]  # the plant's range of {} [{}]\n", number(m.min), number(m.max),
                       m.name, m.unit);
      if (rate_limit)
        s += fmt::format("        - rate_limit: {}  # the agents' rate_max [%/min], per sample\n", number(rate));
    }
    return s;
  };

  // The schema's defaults are filled in: `rule` and its keys are always there.
  const json& rule_defaults = spec.at("rule");
  const double pb_default = rule_defaults.at("pb").get<double>();
  const double rate_default = rule_defaults.at("rate_max").get<double>();
  const std::string period = rule_defaults.at("period").get<std::string>();
  const std::string spec_name = spec_path.filename().string();

  // The validation swap: PI agents under the selector chain.
  std::string pi = header(spec_name, design, "The validation swap: one PI agent per constraint under the selector chain.", point);
  pi += fmt::format("architecture: {}_validation\ndescription: {}\nagents:\n",
                    design, scalar(fmt::format("PI operator agents tuned by SIMC under the selector chain ({}).", design)));
  for (const auto& l : loops) {
    pi += fmt::format("  - name: {}\n    plugin: pi\n    mv: {}\n    period: sample\n    priority: {}\n    params:\n",
                      l.name, scalar(l.mv), l.priority);
    pi += fmt::format("      cv: {}\n      sp: {}\n", scalar(l.cv), scalar(l.sp));
    pi += fmt::format("      Kc: {}  # {}\n", l.Kc_text, l.Kc_note);
    pi += fmt::format("      Ti: {}  # {}\n", l.Ti_text, l.Ti_note);
  }
  pi += chain_text(false, 0.0);

  // Rule-MAS and B share the rule law's parameters.
  auto rule_params = [&](const Loop& l, const std::string& indent) {
    const Mv& mv = mvs[index_in(mv_names, l.mv)];
    const bool up = l.selector == "max";
    std::string s;
    s += fmt::format("{}cv: {}\n{}sp: {}\n{}constraint: {}\n", indent, scalar(l.cv), indent, scalar(l.sp), indent,
                     l.direction);
    const double idle = l.spec.contains("u_idle") ? l.spec.at("u_idle").get<double>() : (up ? mv.min : mv.max);
    const double sat = l.spec.contains("u_saturate") ? l.spec.at("u_saturate").get<double>() : (up ? mv.max : mv.min);
    s += fmt::format("{}u_idle: {}  # {}\n", indent, number(idle),
                     l.spec.contains("u_idle") ? "the spec's"
                                               : fmt::format("{} {} {} needs {} {} ({}-type): idle at the {} end of "
                                                             "its range",
                                                             l.cv, relation(l), l.sp, l.mv, up ? "up" : "down",
                                                             up ? "MAX" : "MIN", up ? "low" : "high"));
    s += fmt::format("{}u_saturate: {}  # {}\n", indent, number(sat),
                     l.spec.contains("u_saturate") ? "the spec's"
                                                   : fmt::format("saturate at the {} end of {}'s range",
                                                                 up ? "high" : "low", l.mv));
    s += fmt::format("{}pb: {}  # {}\n", indent, number(l.spec.value("pb", pb_default)),
                     l.spec.contains("pb") ? fmt::format("the spec's band for {} [{}]", l.name, l.unit)
                                           : fmt::format("the spec's default band [{}]", l.unit));
    s += fmt::format("{}rate_max: {}  # {} [%/min]\n", indent, number(l.spec.value("rate_max", rate_default)),
                     l.spec.contains("rate_max") ? "the spec's for " + l.name : std::string("the spec's default"));
    s += fmt::format("{}unit: {}\n{}mv_label: {}\n", indent, scalar(l.unit), indent, scalar(mv.label));
    return s;
  };

  std::string rm = header(spec_name, design,
                          "Rule-MAS: one rule agent (a proportional band with a slew limit) per constraint under the "
                          "selector chain.",
                          point);
  rm += fmt::format("architecture: {}_rule_mas\ndescription: {}\nagents:\n", design,
                    scalar(fmt::format("Rule-based operator agents under the selector chain ({}).", design)));
  for (const auto& l : loops) {
    rm += fmt::format("  - name: {}\n    plugin: rule\n    mv: {}\n    period: {}\n    priority: {}\n    params:\n",
                      l.name, scalar(l.mv), period, l.priority);
    rm += rule_params(l, "      ");
  }
  rm += chain_text(false, 0.0);

  std::string b = header(spec_name, design,
                         "B: one LLM operator agent per constraint under the selector chain, the emulated backend "
                         "by default (an offline stand-in); prompt templates in prompts/.",
                         point);
  b += fmt::format("architecture: {}_llm_mas_b\ndescription: {}\n", design,
                   scalar(fmt::format("LLM operator agents under the selector chain ({}).", design)));
  b += "llm_backends:\n  operator: {plugin: emulated}\nllm_deadline: 30 s\nprompts:\n"
       "  operator_system: prompts/operator_system.txt\n  operator_identity: prompts/operator_identity.txt\n"
       "  operator_state: prompts/operator_state.txt\nagents:\n";
  for (const auto& l : loops) {
    b += fmt::format("  - name: {}\n    plugin: llm\n    mv: {}\n    period: {}\n    priority: {}\n    params:\n",
                     l.name, scalar(l.mv), period, l.priority);
    b += rule_params(l, "      ");
    if (l.spec.contains("llm_Ti")) {
      b += fmt::format("      Ti: {}  # the spec's Lever B integral time for {}\n", duration_text(l.spec.at("llm_Ti")),
                       l.name);
    } else {
      b += fmt::format("      Ti: {} s  # Lever B: 4 x the loop's SIMC Ti ({} s), in whole seconds\n",
                       number(std::round(4.0 * l.pair->pi.Ti)), g6(l.pair->pi.Ti));
    }
    if (l.priority == "safety") b += "      safety_override: true  # a safety constraint: held to its rule envelope\n";
    b += "      prompts: {system: operator_system, identity: operator_identity, state: operator_state}\n";
  }
  b += chain_text(true, rate_default);

  out.files = {{"validation_swap.yaml", pi},
               {"rule_mas.yaml", rm},
               {"llm_mas_b.yaml", b},
               {"prompts/operator_system.txt", system_prompt(mvs, loops, tuned.point.state_descriptions())},
               {"prompts/operator_identity.txt", kIdentityPrompt},
               {"prompts/operator_state.txt", kStatePrompt}};

  // The summary: the pairs and their tuning, then the chains.
  std::string sum = fmt::format("design {} at: {}\nSIMC rule: {}\n\n", design, point, rule.text());
  sum += "| agent | pair | relative gain | Kp | tau [s] | theta [s] | Kc (SIMC) | Kc | Ti [s] | stage |\n"
         "|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& l : loops)
    sum += fmt::format("| {} | {}:{} | {} | {} | {} | {} | {} | {} | {} | {} {} |\n", l.name, l.mv, l.cv,
                       g6(rga_of(l.cv, l.mv)), g6(l.pair->model.Kp), g6(l.pair->model.tau), g6(l.pair->model.theta),
                       g6(l.pair->pi.Kc), l.Kc_text, l.Ti_text, l.priority,
                       mvs[index_in(mv_names, l.mv)].direct ? "direct" : l.selector);
  sum += "\n";
  for (const auto& m : mvs) {
    std::vector<std::string> st;
    if (m.direct) {
      for (const auto& l : loops)
        if (l.mv == m.name) st.push_back("direct " + l.name);
    } else {
      st.push_back("init " + m.init);
    }
    for (const auto& s : chains[m.name]) {
      std::vector<std::string> a;
      for (const Loop* l : s.agents) a.push_back(l->name);
      st.push_back(fmt::format("{} [{}]", s.selector, fmt::join(a, ", ")));
    }
    st.push_back(fmt::format("clip [{}, {}]", number(m.min), number(m.max)));
    sum += fmt::format("{}: {}\n", m.name, fmt::join(st, " -> "));
  }
  out.summary = sum;
  return out;
}

void write_generation(const Generation& g, const std::filesystem::path& dir, bool force) {
  namespace fs = std::filesystem;
  const auto& own = generated_file_names();
  std::error_code ec;
  const auto status = fs::symlink_status(dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status))
      throw ConfigError(fmt::format("{}: exists and is not a directory; choose another --out", dir.string()));
    std::vector<std::string> found, foreign;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      const std::string name = fs::relative(it->path(), dir).generic_string();
      if (it->is_directory() && !it->is_symlink() && name == "prompts") continue;
      const bool mine = index_in(own, name) < own.size() && it->is_regular_file() && !it->is_symlink();
      (mine ? found : foreign).push_back(name);
    }
    if (ec) throw ConfigError(fmt::format("{}: cannot read: {}", dir.string(), ec.message()));
    std::sort(foreign.begin(), foreign.end());
    if (!found.empty() || !foreign.empty()) {
      if (!force)
        throw ConfigError(fmt::format(
            "{}: exists and is not empty; use --force to replace architectures generated there or --out to choose "
            "another",
            dir.string()));
      if (!foreign.empty())
        throw ConfigError(fmt::format("{}: holds files design generate did not write ({}); --force replaces only "
                                      "its own",
                                      dir.string(), fmt::join(foreign, ", ")));
    }
  }
  fs::create_directories(dir / "prompts", ec);
  if (ec) throw ConfigError(fmt::format("{}: cannot create: {}", dir.string(), ec.message()));
  for (const auto& f : g.files) {
    const fs::path final_path = dir / f.name, tmp = dir / (f.name + ".tmp");
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out << f.text;
      out.flush();
      if (!out) throw RunError(fmt::format("{}: cannot write", tmp.string()));
    }
    fs::rename(tmp, final_path, ec);
    if (ec) throw RunError(fmt::format("{}: cannot write: {}", final_path.string(), ec.message()));
  }
}

}  // namespace arcmas::design
