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
#include "arcmas/duration.hpp"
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

// One agent of the spec: a constraint it defends (a lower or an upper limit
// on a CV), or a loop of `loops` that holds its CV at a setpoint (tracking).
struct Loop {
  std::string name, cv, sp, direction, priority, mv, unit, ptr;
  bool mv_given{false};
  bool tracking{false};  // a loop of `loops`: a PI agent, its MV's first stage
  json spec;  // the constraint as written, for its overrides
  const PairAnalysis* pair{nullptr};
  std::string selector;  // "min" or "max": what the MV's chain does with this agent (a constraint)
  Fopdt model;           // the pair's model, read as this agent's `model` says
  std::string model_kind;
  PiSettings pi;         // the pair's SIMC settings under this agent's tau_c rule
  TauCRule rule;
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
      if (l.mv == m.name && l.pair && done.insert(l.cv).second) (l.model.Kp > 0 ? raises : lowers).push_back(l.cv);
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

// The constraints among @p agents (the prompts speak of them alone).
std::vector<Loop> constraints_of(const std::vector<Loop>& agents) {
  std::vector<Loop> out;
  for (const auto& l : agents)
    if (!l.tracking) out.push_back(l);
  return out;
}

// controller.yaml: the plugin and params the spec names, written as block
// YAML, where a string "${AGENT.Kc}" or "${AGENT.Ti}" becomes that agent's
// tuned number, with a comment saying where it came from.
std::string controller_text(const Document& doc, const std::vector<Loop>& agents, const std::string& design,
                            const std::string& head) {
  static const std::regex ref(R"(^\$\{([A-Za-z0-9_]+)\.(Kc|Ti)\}$)");
  auto value_of = [&](const json& v, const std::string& ptr, std::string* note) -> json {
    if (!v.is_string() || v.get<std::string>().find("${") == std::string::npos) return v;
    const std::string text = v.get<std::string>();
    std::smatch m;
    if (!std::regex_match(text, m, ref))
      throw ConfigError(locate(doc.map, ptr, fmt::format("'{}' is not a reference; write \"${{AGENT.Kc}}\" or "
                                                         "\"${{AGENT.Ti}}\" alone in the string",
                                                         text)));
    const auto it = std::find_if(agents.begin(), agents.end(), [&](const Loop& l) { return l.name == m[1].str(); });
    if (it == agents.end()) {
      std::vector<std::string> names;
      for (const auto& l : agents) names.push_back(l.name);
      throw ConfigError(locate(doc.map, ptr, fmt::format("no loop or constraint named '{}'; the spec's: {}",
                                                         m[1].str(), fmt::join(names, ", "))));
    }
    const bool kc = m[2].str() == "Kc";
    if (note) *note = fmt::format("{}'s {}: {}", it->name, m[2].str(), kc ? it->Kc_note : it->Ti_note);
    return kc ? it->Kc : it->Ti;
  };
  auto flat = [&](auto&& self, const json& v, const std::string& ptr) -> json {
    if (v.is_object()) {
      json o = json::object();
      for (const auto& [k, x] : v.items()) o[k] = self(self, x, child_pointer(ptr, k));
      return o;
    }
    if (v.is_array()) {
      json a = json::array();
      for (std::size_t i = 0; i < v.size(); ++i) a.push_back(self(self, v[i], ptr + "/" + std::to_string(i)));
      return a;
    }
    return value_of(v, ptr, nullptr);
  };
  auto leaf = [&](const json& v) {
    if (v.is_string()) return scalar(v.get<std::string>());
    if (v.is_number()) return number(v.get<double>());
    return v.dump();
  };
  auto block = [&](auto&& self, const json& obj, const std::string& ptr, const std::string& indent) -> std::string {
    // In the spec's order (a JSON object keeps its keys sorted).
    std::vector<std::pair<std::pair<int, int>, std::string>> keys;
    for (const auto& [k, x] : obj.items()) {
      const auto loc = doc.map.find(child_pointer(ptr, k));
      keys.push_back({loc ? std::pair<int, int>{loc->line, loc->column} : std::pair<int, int>{0, 0}, k});
    }
    std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string s;
    for (const auto& [loc, k] : keys) {
      const json& x = obj.at(k);
      const std::string at = child_pointer(ptr, k);
      if (x.is_object() && !x.empty()) {
        s += fmt::format("{}{}:\n", indent, scalar(k)) + self(self, x, at, indent + "  ");
      } else if (x.is_array()) {
        s += fmt::format("{}{}: {}\n", indent, scalar(k), flat(flat, x, at).dump());
      } else {
        std::string note;
        const json v = value_of(x, at, &note);
        s += fmt::format("{}{}: {}{}\n", indent, scalar(k), leaf(v), note.empty() ? "" : "  # " + note);
      }
    }
    return s;
  };
  const json& c = doc.json.at("controller");
  std::string s = head;
  s += fmt::format("architecture: {}_controller\ndescription: {}\n", design,
                   scalar(fmt::format("The {} controller plugin ({}).", c.at("plugin").get<std::string>(), design)));
  s += fmt::format("controller:\n  plugin: {}\n  period: {}\n  params:\n", scalar(c.at("plugin").get<std::string>()),
                   c.at("period").get<std::string>());
  s += block(block, c.at("params"), "/controller/params", "    ");
  return s;
}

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
  Document doc = load_yaml_file(spec);
  const json schema = load_schema_file(schema_dir() / "design.schema.json");
  validate_against(doc, schema);
  sdk::fill_defaults(doc.json, schema);
  std::vector<std::pair<std::string, std::string>> out;
  for (const char* list : {"loops", "constraints"})
    if (doc.json.contains(list))
      for (const auto& c : doc.json.at(list))
        out.emplace_back(c.at("name").get<std::string>(), c.at("priority").get<std::string>());
  return out;
}

const std::vector<std::string>& generated_file_names() {
  static const std::vector<std::string> names = {"validation_swap.yaml", "rule_mas.yaml", "llm_mas_b.yaml", "controller.yaml",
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
    if (mv.direct && !mv.init.empty())
      throw error_at(mv.ptr, fmt::format("MV '{}' has two first stages: init (a schedule) or direct: true, not both",
                                         mv.name));
    const InputInfo& info = start.input_infos().at(k);
    mv.unit = info.signal.unit;
    mv.min = info.min;
    mv.max = info.max;
    mv.range_given = info.range_given;
    mvs.push_back(mv);
    mv_names.push_back(mv.name);
  }

  // The agents: the loops first, then the constraints, each in the spec's order.
  std::vector<Loop> loops;
  std::vector<std::string> names;
  auto read_entry = [&](const json& c, const std::string& ptr, bool tracking) {
    Loop l;
    l.spec = c;
    l.ptr = ptr;
    l.tracking = tracking;
    l.name = c.at("name").get<std::string>();
    l.cv = c.at("cv").get<std::string>();
    l.sp = c.at("sp").get<std::string>();
    l.direction = tracking ? "" : c.at("direction").get<std::string>();
    l.priority = c.at("priority").get<std::string>();
    const char* what = tracking ? "loop" : "constraint";
    if (index_in(names, l.name) < names.size())
      throw error_at(l.ptr + "/name", fmt::format("{} '{}': the name is taken; each names its own agent", what, l.name));
    names.push_back(l.name);
    const std::size_t s = index_in(states, l.cv);
    if (s == states.size())
      throw error_at(l.ptr + "/cv", fmt::format("unknown CV '{}'; the CVs are states of plant '{}': {}", l.cv,
                                                start.plugin(), fmt::join(states, ", ")));
    l.unit = start.state_descriptions().at(s).unit;
    l.rule = rule;
    l.model_kind = c.value("model", spec.at("model").get<std::string>());
    if (c.contains("tau_c")) try {
        const json& t = c.at("tau_c");
        l.rule = TauCRule::parse(t.is_number() ? number(t.get<double>()) : t.get<std::string>());
      } catch (const std::invalid_argument& e) {
        throw error_at(l.ptr + "/tau_c", e.what());
      }
    if (c.contains("mv")) {
      l.mv = c.at("mv").get<std::string>();
      l.mv_given = true;
      const std::size_t k = index_in(mv_names, l.mv);
      if (k == mv_names.size())
        throw error_at(l.ptr + "/mv",
                       index_in(inputs, l.mv) == inputs.size()
                           ? fmt::format("plant '{}' has no input '{}'; its inputs: {}", start.plugin(), l.mv,
                                         fmt::join(inputs, ", "))
                           : fmt::format("'{}' is not among the spec's mvs ({}); list it there with its label and "
                                         "first stage",
                                         l.mv, fmt::join(mv_names, ", ")));
      if (tracking && (mvs[k].direct || !mvs[k].init.empty()))
        throw error_at(l.ptr + "/mv", fmt::format("MV '{}' has its first stage already ({}); a loop that holds a "
                                                  "setpoint is its MV's first stage: drop the MV's {}",
                                                  l.mv, mvs[k].direct ? "direct: true" : "init: " + mvs[k].init,
                                                  mvs[k].direct ? "direct" : "init"));
    }
    loops.push_back(std::move(l));
  };
  if (spec.contains("loops"))
    for (std::size_t i = 0; i < spec.at("loops").size(); ++i)
      read_entry(spec.at("loops").at(i), "/loops/" + std::to_string(i), true);
  if (spec.contains("constraints"))
    for (std::size_t i = 0; i < spec.at("constraints").size(); ++i)
      read_entry(spec.at("constraints").at(i), "/constraints/" + std::to_string(i), false);
  if (loops.empty())
    throw error_at("/mvs", "the spec has no agent: list at least one loop (under loops) or constraint (under "
                           "constraints)");

  // Every CV of the spec, and those of the loops and of the constraints apart:
  // each kind is paired on the relative gains among its own CVs.
  std::vector<std::string> cvs, loop_cvs, constraint_cvs;
  for (const auto& l : loops) {
    for (auto* list : {&cvs, l.tracking ? &loop_cvs : &constraint_cvs})
      if (index_in(*list, l.cv) == list->size()) list->push_back(l.cv);
  }

  // The analysis gives each pair's model; its SIMC settings come from each
  // agent's own tau_c rule below, so the analysis is asked for a rule that
  // any model satisfies.
  auto analyse = [&](const std::vector<PairRequest>& pairs) {
    AnalysisRequest req;
    req.scenario = scenario;
    req.at = held;
    req.pairs = pairs;
    req.cvs = cvs;
    req.rule = TauCRule{TauCRule::Kind::fixed, 1.0};
    try {
      return analyse_plant(req);
    } catch (const ConfigError& e) {
      // The analysis speaks in the command line's flags; the spec has keys.
      static const std::regex at_flag("(^|: )--at "), pair_flag("(^|: )--pair ");
      const std::string what = std::regex_replace(std::regex_replace(e.what(), at_flag, "$1"), pair_flag, "$1pair ");
      throw error_at(spec.contains("at") ? "/at" : "/scenario", what);
    }
  };

  // G(0) of the spec's CVs (rows) and MVs (columns): the RGA pairs what the
  // spec leaves open and judges what it gives.
  const PlantAnalysis plant = analyse({});
  auto gain_matrix = [&](const std::vector<std::string>& rows, const std::vector<std::string>& cols) {
    Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t r = 0; r < rows.size(); ++r)
      for (std::size_t c = 0; c < cols.size(); ++c)
        M(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            plant.gain(static_cast<Eigen::Index>(index_in(plant.model.outputs, rows[r])),
                       static_cast<Eigen::Index>(index_in(plant.model.inputs, cols[c])));
    return M;
  };
  auto full_rank = [&](const std::vector<std::string>& rows, const std::vector<std::string>& cols) {
    const Eigen::MatrixXd M = gain_matrix(rows, cols);
    if (gain_rank(M) < std::min(M.rows(), M.cols()))
      throw error_at(spec.contains("at") ? "/at" : "/scenario",
                     fmt::format("G(0) of the CVs ({}) and MVs ({}) is singular (rank {} of {}) at {}: an MV moves "
                                 "no CV at steady state, or two act alike; no pairing or tuning can be had here",
                                 fmt::join(rows, ", "), fmt::join(cols, ", "), gain_rank(M),
                                 std::min(M.rows(), M.cols()), plant.point.text()));
    return M;
  };
  full_rank(cvs, mv_names);
  // The loops pair among the MVs no other first stage takes; the
  // constraints among all the spec's MVs.
  std::vector<std::string> loop_mvs;
  for (const auto& m : mvs)
    if (!m.direct && m.init.empty()) loop_mvs.push_back(m.name);
  const Eigen::MatrixXd loop_rga =
      loop_cvs.empty() || loop_mvs.empty() ? Eigen::MatrixXd() : relative_gain_array(full_rank(loop_cvs, loop_mvs));
  const Eigen::MatrixXd constraint_rga =
      constraint_cvs.empty() ? Eigen::MatrixXd() : relative_gain_array(full_rank(constraint_cvs, mv_names));
  auto rga_of = [&](const Loop& l, const std::string& mv) {
    if (l.tracking)
      return loop_rga(static_cast<Eigen::Index>(index_in(loop_cvs, l.cv)),
                      static_cast<Eigen::Index>(index_in(loop_mvs, mv)));
    return constraint_rga(static_cast<Eigen::Index>(index_in(constraint_cvs, l.cv)),
                          static_cast<Eigen::Index>(index_in(mv_names, mv)));
  };

  Generation out;
  // Loops: one per MV; those the spec leaves open take, one at a time, the
  // largest relative gain left among the free MVs.
  std::set<std::string> held_mvs;
  for (const auto& l : loops)
    if (l.tracking && l.mv_given && !held_mvs.insert(l.mv).second)
      throw error_at(l.ptr + "/mv", fmt::format("MV '{}' holds a loop already; '{}' would be a second on it", l.mv,
                                                l.name));
  for (;;) {
    Loop* best = nullptr;
    std::string best_mv;
    for (auto& l : loops) {
      if (!l.tracking || l.mv_given || !l.mv.empty()) continue;
      for (const auto& mv : loop_mvs)
        if (held_mvs.count(mv) == 0 && (!best || rga_of(l, mv) > rga_of(*best, best_mv))) {
          best = &l;
          best_mv = mv;
        }
      if (!best || rga_of(*best, best_mv) <= 0.0)
        throw error_at(l.ptr, fmt::format("no free MV of the spec has a positive relative gain on {} (the MVs a loop "
                                          "may take: those with neither init nor direct{}); give the loop its mv",
                                          l.cv, loop_mvs.empty() ? ", and there are none" : ""));
    }
    if (!best) break;
    best->mv = best_mv;
    held_mvs.insert(best_mv);
  }
  for (auto& l : loops) {
    if (!l.tracking && !l.mv_given) {
      std::optional<std::size_t> best;
      for (std::size_t c = 0; c < mvs.size(); ++c) {
        const bool taken = mvs[c].direct && std::any_of(loops.begin(), loops.end(), [&](const Loop& o) {
                             return &o != &l && o.mv == mvs[c].name;
                           });
        if (taken) continue;
        if (!best || rga_of(l, mvs[c].name) > rga_of(l, mvs[*best].name)) best = c;
      }
      if (!best || rga_of(l, mvs[*best].name) <= 0.0)
        throw error_at(l.ptr, fmt::format("no MV of the spec has a positive relative gain on {}; give the "
                                          "constraint its mv",
                                          l.cv));
      l.mv = mvs[*best].name;
    }
    const double lambda = rga_of(l, l.mv);
    if (lambda < kNegativeRga)
      out.warnings.push_back(fmt::format(
          "{}warning: {}: the pair {}:{} has a negative relative gain ({}): closing the other loops reverses its "
          "gain's sign; pair {} with another MV",
          where(l.ptr + (l.mv_given ? "/mv" : "")), pointer_to_key(l.ptr), l.mv, l.cv, g6(lambda), l.cv));
  }
  for (const auto& m : mvs) {
    if (m.direct) {
      int n = 0;
      for (const auto& l : loops)
        if (l.mv == m.name && ++n > 1)
          throw error_at(l.ptr + (l.mv_given ? "/mv" : ""),
                         fmt::format("MV '{}' is direct (split-parallel): one constraint drives it, and '{}' would "
                                     "be a second",
                                     m.name, l.name));
    }
    if (!m.direct && m.init.empty() && held_mvs.count(m.name) == 0)
      throw error_at(m.ptr, fmt::format("MV '{}' has no first stage: give it init (a schedule) or direct: true, or "
                                        "hold a setpoint with it in a loop of `loops`",
                                        m.name));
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
    // The analysis's model is the first-order reading (tau the time to
    // 63 %, theta the actuator lag); the two-point one reads tau and an
    // apparent delay off the 28 % and 63 % times of the lag-free response.
    l.model = p.model;
    if (l.model_kind == "two_point") {
      l.model.tau = 1.5 * (p.step.t63_s - p.step.t28_s);
      // A first-order response reads as tau = t63 and no delay; what the
      // bisection of the two times leaves (some 1e-12 s) is no delay.
      const double delay = p.step.t63_s - l.model.tau;
      l.model.theta = (delay > 1e-9 * p.step.t63_s ? delay : 0.0) + p.model.theta;
    }
    if (!l.tracking) l.selector = selector_for(l.direction == "lower", l.model.Kp);
    try {
      l.pi = simc(l.model, l.rule);
    } catch (const std::invalid_argument& e) {
      throw error_at(l.spec.contains("tau_c") ? l.ptr + "/tau_c" : (spec.contains("tau_c") ? "/tau_c" : l.ptr),
                     fmt::format("{}:{}: {}", l.mv, l.cv, e.what()));
    }
    const json rounding = l.spec.value("round", json::object());
    const Digits kc_digits = rounding.contains("Kc") ? read_digits(rounding, "Kc") : kc_default;
    const Digits ti_digits = rounding.contains("Ti") ? read_digits(rounding, "Ti") : ti_default;
    const std::string model =
        fmt::format("Kp {} {}, tau {} s, theta {} s{}, rule {}", g6(l.model.Kp), per(l.unit, mv.unit),
                    g6(l.model.tau), g6(l.model.theta),
                    l.model_kind == "two_point" ? fmt::format(" (two-point: t28 {} s, t63 {} s)", g6(p.step.t28_s),
                                                              g6(p.step.t63_s))
                                                : "",
                    l.rule.text());
    if (l.spec.contains("Kc")) {
      l.Kc = l.spec.at("Kc").get<double>();
      l.Kc_text = number(l.Kc);
      l.Kc_note = fmt::format("the spec's Kc for {} (SIMC gives {})", l.name, g6(l.pi.Kc));
    } else {
      l.Kc = rounded(l.pi.Kc, kc_digits);
      l.Kc_text = number(l.Kc);
      l.Kc_note = fmt::format("SIMC: {}: Kc {} {}; {}", model, g6(l.pi.Kc), per(mv.unit, l.unit),
                              rounding_note(kc_digits));
    }
    if (l.spec.contains("Ti")) {
      l.Ti = sdk::duration_text_seconds(l.spec.at("Ti").is_number() ? number(l.spec.at("Ti").get<double>())
                                                                    : l.spec.at("Ti").get<std::string>())
                 .value_or(0.0);  // the schema has checked it is a positive duration
      l.Ti_text = duration_text(l.spec.at("Ti"));
      l.Ti_note = fmt::format("the spec's Ti for {} (SIMC gives {} s)", l.name, g6(l.pi.Ti));
    } else {
      l.Ti = rounded(l.pi.Ti, ti_digits);
      l.Ti_text = number(l.Ti) + " s";
      l.Ti_note = fmt::format("SIMC: Ti = min(tau, 4 (tau_c + theta)) = {} s, tau_c {} s; {}", g6(l.pi.Ti),
                              g6(l.pi.tau_c), rounding_note(ti_digits));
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
        if (l.tracking || l.mv != m.name || l.priority != prio) continue;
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
    if (held_mvs.count(m.name) == 0 &&
        std::none_of(loops.begin(), loops.end(), [&](const Loop& l) { return l.mv == m.name; }))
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
      } else if (held_mvs.count(m.name) > 0) {
        const auto it = std::find_if(loops.begin(), loops.end(),
                                     [&](const Loop& l) { return l.tracking && l.mv == m.name; });
        s += fmt::format("        - direct: {}  # the loop: {} follows {}\n", it->name, it->cv, it->sp);
      } else {
        s += fmt::format("        - init: {}  # the spec's first stage\n", scalar(m.init));
      }
      for (const auto& st : chains[m.name]) {
        std::vector<std::string> agents, why;
        for (const Loop* l : st.agents) {
          agents.push_back(l->name);
          why.push_back(fmt::format("{} {} {}", l->cv, relation(*l), l->sp));
        }
        const bool raises = st.agents.front()->model.Kp > 0;
        s += fmt::format("        - {}: [{}]  # {}: {}; {} {} {}, so {}\n", st.selector, fmt::join(agents, ", "),
                         st.priority, fmt::join(why, ", "), m.name, raises ? "raises" : "lowers",
                         st.agents.front()->cv, st.selector == "max" ? "MAX (push up)" : "MIN (push down)");
      }
      s += fmt::format("        - clip: [{}, {}]  # the plant's range of {} [{}]\n", number(m.min), number(m.max),
                       m.name, m.unit);
      const bool guarded = std::any_of(loops.begin(), loops.end(), [&](const Loop& l) { return !l.tracking && l.mv == m.name; });
      if (rate_limit && guarded)  // an MV only a loop moves keeps the loop's own pace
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

  // A PI agent: every agent of the validation swap, and the loops in each
  // architecture.
  auto pi_agent = [&](const Loop& l) {
    std::string s =
        fmt::format("  - name: {}\n    plugin: pi\n    mv: {}\n    period: sample\n    priority: {}\n    params:\n",
                    l.name, scalar(l.mv), l.priority);
    s += fmt::format("      cv: {}\n      sp: {}\n", scalar(l.cv), scalar(l.sp));
    s += fmt::format("      Kc: {}  # {}\n", l.Kc_text, l.Kc_note);
    s += fmt::format("      Ti: {}  # {}\n", l.Ti_text, l.Ti_note);
    return s;
  };
  const bool has_loops = !held_mvs.empty();
  const std::string loops_note = has_loops ? " The loops that hold setpoints are PI agents in it." : "";

  // The validation swap: PI agents under the selector chain.
  std::string pi = header(spec_name, design,
                          has_loops ? "The validation swap: one PI agent per loop and per constraint under the selector "
                                      "chain."
                                    : "The validation swap: one PI agent per constraint under the selector chain.",
                          point);
  pi += fmt::format("architecture: {}_validation\ndescription: {}\nagents:\n",
                    design, scalar(fmt::format("PI operator agents tuned by SIMC under the selector chain ({}).", design)));
  for (const auto& l : loops) pi += pi_agent(l);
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

  // Lever B's integral time of a rule or llm agent.
  auto lever_b_ti = [&](const Loop& l) {
    if (l.spec.contains("llm_Ti"))
      return fmt::format("      Ti: {}  # the spec's Lever B integral time for {}\n", duration_text(l.spec.at("llm_Ti")),
                         l.name);
    return fmt::format("      Ti: {} s  # Lever B: 4 x the loop's SIMC Ti ({} s), in whole seconds\n",
                       number(std::round(4.0 * l.pi.Ti)), g6(l.pi.Ti));
  };
  const bool rule_lever_b = rule_defaults.at("lever_b").get<bool>();

  std::string rm = header(spec_name, design,
                          "Rule-MAS: one rule agent (a proportional band with a slew limit) per constraint under the "
                          "selector chain." + loops_note,
                          point);
  rm += fmt::format("architecture: {}_rule_mas\ndescription: {}\nagents:\n", design,
                    scalar(fmt::format("Rule-based operator agents under the selector chain ({}).", design)));
  for (const auto& l : loops) {
    if (l.tracking) {
      rm += pi_agent(l);
      continue;
    }
    rm += fmt::format("  - name: {}\n    plugin: rule\n    mv: {}\n    period: {}\n    priority: {}\n    params:\n",
                      l.name, scalar(l.mv), period, l.priority);
    rm += rule_params(l, "      ");
    if (rule_lever_b) rm += "      lever_b: true  # the spec's rule.lever_b\n" + lever_b_ti(l);
  }
  rm += chain_text(false, 0.0);

  std::string b = header(spec_name, design,
                         "B: one LLM operator agent per constraint under the selector chain, the emulated backend "
                         "by default (an offline stand-in); prompt templates in prompts/." + loops_note,
                         point);
  b += fmt::format("architecture: {}_llm_mas_b\ndescription: {}\n", design,
                   scalar(fmt::format("LLM operator agents under the selector chain ({}).", design)));
  b += "llm_backends:\n  operator: {plugin: emulated}\nllm_deadline: 30 s\nprompts:\n"
       "  operator_system: prompts/operator_system.txt\n  operator_identity: prompts/operator_identity.txt\n"
       "  operator_state: prompts/operator_state.txt\nagents:\n";
  for (const auto& l : loops) {
    if (l.tracking) {
      b += pi_agent(l);
      continue;
    }
    b += fmt::format("  - name: {}\n    plugin: llm\n    mv: {}\n    period: {}\n    priority: {}\n    params:\n",
                     l.name, scalar(l.mv), period, l.priority);
    b += rule_params(l, "      ");
    b += lever_b_ti(l);
    if (l.priority == "safety") b += "      safety_override: true  # a safety constraint: held to its rule envelope\n";
    b += "      prompts: {system: operator_system, identity: operator_identity, state: operator_state}\n";
  }
  b += chain_text(rule_defaults.at("chain_rate_limit").get<bool>(), rate_default);

  out.files = {{"validation_swap.yaml", pi},
               {"rule_mas.yaml", rm},
               {"llm_mas_b.yaml", b},
               {"prompts/operator_system.txt", system_prompt(mvs, constraints_of(loops), tuned.point.state_descriptions())},
               {"prompts/operator_identity.txt", kIdentityPrompt},
               {"prompts/operator_state.txt", kStatePrompt}};

  if (spec.contains("controller")) out.files.push_back({"controller.yaml", controller_text(doc, loops, design, header(spec_name, design, "The monolithic controller the spec names, its params as the spec gives them with the tuned numbers put in.", point))});

  // The summary: the pairs and their tuning, then the chains.
  std::string sum = fmt::format("design {} at: {}\nSIMC rule: {}\n\n", design, point, rule.text());
  sum += "| agent | pair | relative gain | Kp | tau [s] | theta [s] | Kc (SIMC) | Kc | Ti [s] | stage |\n"
         "|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& l : loops)
    sum += fmt::format("| {} | {}:{} | {} | {} | {} | {} | {} | {} | {} | {} {} |\n", l.name, l.mv, l.cv,
                       g6(rga_of(l, l.mv)), g6(l.model.Kp), g6(l.model.tau), g6(l.model.theta),
                       g6(l.pi.Kc), l.Kc_text, l.Ti_text, l.priority,
                       l.tracking ? "loop" : mvs[index_in(mv_names, l.mv)].direct ? "direct" : l.selector);
  sum += "\n";
  for (const auto& m : mvs) {
    std::vector<std::string> st;
    if (m.direct || held_mvs.count(m.name) > 0) {
      for (const auto& l : loops)
        if (l.mv == m.name && (m.direct || l.tracking)) st.push_back("direct " + l.name);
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
