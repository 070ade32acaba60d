#include "llm_supervisor.hpp"

#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/llm_failure.hpp"
#include "llm_supervisor_schema.hpp"

namespace arcmas::plugins {

namespace {

using Kind = sdk::PromptFields::Kind;

// Slots: the system's first, then the state's own (the state template may
// use both).
enum Slot : std::size_t {
  kChain,
  kKnobs,
  kRegimes,
  kRegimeField,
  kRationaleMax,
  kPeriodS,
  kAnswerFields,
  kSystemCount,
  kT = kSystemCount,
  kRateWindowS,
  kCvs,
  kMvs,
  kTunables,
  kRegime,
  kAgents,
  kStateCount
};

sdk::PromptFields make_fields(bool state) {
  sdk::PromptFields f = {
      {"chain", Kind::text},         // the agents by MV, highest priority first, from the network
      {"knobs", Kind::text},         // one line per tunable: name, unit, bounds, description
      {"regimes", Kind::text},       // the declared regimes, comma-separated
      {"regime_field", Kind::text},  // the answer's regime field
      {"rationale_max", Kind::integer},
      {"period_s", Kind::number},     // the supervisory period
      {"answer_fields", Kind::text},  // the answer's fields, comma-separated
  };
  if (state) {
    f.add("t", Kind::integer);             // simulated time [whole s]
    f.add("rate_window_s", Kind::number);  // the window of the rates
    f.add("cvs", Kind::text);              // one line per CV: value and rate
    f.add("mvs", Kind::text);              // one line per MV: value, binding stage, winner switches
    f.add("tunables", Kind::text);         // the values in force
    f.add("regime", Kind::text);           // the last accepted regime, "none yet" before
    f.add("agents", Kind::text);           // one line per agent
  }
  return f;
}

std::string num(const nlohmann::json& v, const char* spec = "{:.4g}") {
  return v.is_number() ? fmt::format(fmt::runtime(spec), v.get<double>()) : "n/a";
}
std::string str(const nlohmann::json& v, const std::string& none = "n/a") {
  return v.is_string() ? v.get<std::string>() : v.is_number_integer() ? v.dump()
                                                                      : none;
}

using sdk::llm::trim;
using sdk::llm::utf8_length;

}  // namespace

const sdk::PromptFields& LlmSupervisor::system_fields() {
  static const sdk::PromptFields f = make_fields(false);
  return f;
}
const sdk::PromptFields& LlmSupervisor::state_fields() {
  static const sdk::PromptFields f = make_fields(true);
  if (f.size() != kStateCount) throw std::logic_error("llm_supervisor: the prompt fields and their slots disagree");
  return f;
}

nlohmann::json LlmSupervisor::answer_schema(const std::vector<sdk::Context::Tunable>& tunables,
                                            const std::vector<std::string>& regimes,
                                            const std::string& regime_field, std::int64_t rationale_max) {
  nlohmann::ordered_json props;
  nlohmann::json required = nlohmann::json::array({regime_field});
  props[regime_field] = {{"type", "string"}, {"enum", regimes}, {"description", "the operating regime"}};
  for (const auto& t : tunables) {
    // Whole numbers within the bounds: a type a server's grammar enforces.
    props[t.name] = {{"type", "integer"},
                     {"minimum", static_cast<std::int64_t>(std::ceil(t.min))},
                     {"maximum", static_cast<std::int64_t>(std::floor(t.max))},
                     {"description", t.description.empty() ? t.name : t.description}};
    required.push_back(t.name);
  }
  props["rationale"] = {{"type", "string"}, {"maxLength", rationale_max}, {"description", "one short sentence"}};
  required.push_back("rationale");
  return {{"type", "object"}, {"additionalProperties", false}, {"required", required}, {"properties", nlohmann::json::parse(props.dump())}};
}

LlmSupervisor::LlmSupervisor(const sdk::Params& params, const sdk::Context& context, sdk::Host& host)
    : host_(host), rules_(sdk::read_regime_rules(params, context)) {
  backend_ = params.string("backend", "supervisor");
  regime_field_ = params.string("regime_field", "mode");
  rationale_max_ = params.integer("rationale_max", 240, 1, 10000);
  max_tokens_ = params.integer("max_tokens", 300, 1, 1000000);
  tunables_ = context.tunables();
  for (const auto& t : tunables_)
    if (t.name == regime_field_ || t.name == "rationale")
      throw sdk::ParamError(params.path("regime_field"), "the tunable '" + t.name + "' has the name of an answer field");
  schema_ = answer_schema(tunables_, rules_.regimes(), regime_field_, rationale_max_);

  if (!params.has("prompts")) throw sdk::ParamError(params.path("prompts"), "missing required parameter");
  const sdk::Params prompts = params.child("prompts");
  const sdk::PromptTemplate system = sdk::prompt_template(prompts, "system", context, system_fields());
  state_ = sdk::prompt_template(prompts, "state", context, state_fields());

  // The static part, the same bytes at every tick.
  sdk::PromptValues s(system_fields());
  std::string knobs, regimes, fields = regime_field_;
  for (const auto& t : tunables_) {
    knobs += fmt::format("- {} [{}], whole numbers in [{}, {}]: {}\n", t.name,
                         t.unit.empty() ? "-" : t.unit, std::ceil(t.min), std::floor(t.max), t.description);
    fields += ", " + t.name;
  }
  fields += ", rationale";
  for (const auto& r : rules_.regimes()) regimes += (regimes.empty() ? "" : ", ") + r;
  const std::string chain = chain_text(context);
  for (auto* p : {&s, &values_}) {
    p->text(kChain, chain);
    p->text(kKnobs, trim(knobs));
    p->text(kRegimes, regimes);
    p->text(kRegimeField, regime_field_);
    p->integer(kRationaleMax, rationale_max_);
    p->number(kPeriodS, context.period_s());
    p->text(kAnswerFields, fields);
  }
  system_text_ = system.render(s);
}

std::string LlmSupervisor::chain_text(const sdk::Context& context) const {
  // Per MV, its network's stages from the last (the most authority) to the
  // first, each with its selector and members, an agent with its CV.
  const auto roles = context.roles();
  auto cv_of = [&](const std::string& name) -> std::string {
    for (const auto& r : roles)
      if (r.name == name) return r.cv.empty() ? "agent" : "agent on " + r.cv;
    return "";
  };
  const auto& net = context.network();
  std::string out;
  for (const auto& mv : context.mvs()) {
    out += mv + ":\n";
    if (net.contains(mv) && net.at(mv).is_array()) {
      const auto& stages = net.at(mv);
      for (auto it = stages.rbegin(); it != stages.rend(); ++it) {
        const auto& members = it->value("members", nlohmann::json::array());
        if (members.empty()) continue;  // a conditioning stage (clip, rate limit)
        std::string names;
        for (const auto& m : members) {
          const std::string n = m.is_string() ? m.get<std::string>() : m.dump();
          const std::string who = cv_of(n);
          names += (names.empty() ? "" : ", ") + n + (who.empty() ? " (a signal)" : " (" + who + ")");
        }
        out += fmt::format("  priority {}  {:<6}  {}\n", it->value("stage", -1), it->value("selector", std::string("?")), names);
      }
    } else {
      for (const auto& r : roles)
        if (r.mv == mv) out += "  " + r.name + (r.cv.empty() ? "" : " (agent on " + r.cv + ")") + "\n";
    }
  }
  return trim(out);
}

std::optional<nlohmann::json> LlmSupervisor::read_answer(const std::string& text, std::string& why) const {
  nlohmann::json a;
  try {
    a = sdk::parse_bounded_json(trim(text));
  } catch (const std::exception& e) {
    why = std::string("malformed: ") + e.what();
    return std::nullopt;
  }
  if (!a.is_object()) {
    why = "schema: the answer is not an object";
    return std::nullopt;
  }
  for (const auto& [k, _] : a.items())
    if (!schema_.at("properties").contains(k)) {
      why = "schema: unknown field '" + k + "'";
      return std::nullopt;
    }
  const auto& enum_ = rules_.regimes();
  if (!a.contains(regime_field_) || !a.at(regime_field_).is_string() ||
      std::find(enum_.begin(), enum_.end(), a.at(regime_field_).get<std::string>()) == enum_.end()) {
    why = "schema: '" + regime_field_ + "' must be one of the declared regimes";
    return std::nullopt;
  }
  nlohmann::json parameters = nlohmann::json::object();
  for (const auto& t : tunables_) {
    // The type is checked here; the bounds are the orchestrator's.
    if (!a.contains(t.name) || !a.at(t.name).is_number() || !std::isfinite(a.at(t.name).get<double>()) ||
        a.at(t.name).get<double>() != std::floor(a.at(t.name).get<double>())) {
      why = "schema: '" + t.name + "' must be a whole number";
      return std::nullopt;
    }
    parameters[t.name] = a.at(t.name);
  }
  if (!a.contains("rationale") || !a.at("rationale").is_string() ||
      utf8_length(a.at("rationale").get<std::string>()) > static_cast<std::size_t>(rationale_max_)) {
    why = fmt::format("schema: 'rationale' must be a string of at most {} characters", rationale_max_);
    return std::nullopt;
  }
  return propose(a.at(regime_field_).get<std::string>(), parameters, a.at("rationale").get<std::string>());
}

nlohmann::json LlmSupervisor::tick(SimTime t_us, const nlohmann::json& snap) {
  auto& p = values_;
  p.integer(kT, t_us / kMicrosPerSecond);
  p.number(kRateWindowS, snap.value("rate_window_s", 0.0));
  std::string cvs, mvs, tun, agents;
  // Copies: items() of a temporary would dangle.
  const nlohmann::json cv_list = snap.value("cvs", nlohmann::json::object());
  const nlohmann::json mv_list = snap.value("mvs", nlohmann::json::object());
  const nlohmann::json tunable_list = snap.value("tunables", nlohmann::json::object());
  const nlohmann::json agent_list = snap.value("agents", nlohmann::json::array());
  for (const auto& [name, c] : cv_list.items())
    cvs += fmt::format("{} = {} {}, rate {} {}/min\n", name, num(c.value("value", nlohmann::json()), "{:.2f}"),
                       c.value("unit", std::string{}), num(c.value("rate_per_min", nlohmann::json()), "{:+.4f}"),
                       c.value("unit", std::string{}));
  for (const auto& [name, m] : mv_list.items())
    mvs += fmt::format("{} = {} %, binding: priority {} ({}, {}), winner switches in the window: {}\n", name,
                       num(m.value("value", nlohmann::json()), "{:.1f}"), str(m.value("stage", nlohmann::json())),
                       str(m.value("selector", nlohmann::json())), str(m.value("winner", nlohmann::json())),
                       str(m.value("winner_switches", nlohmann::json()), "0"));
  for (const auto& [name, v] : tunable_list.items())
    tun += (tun.empty() ? "" : ", ") + name + " = " + num(v);
  for (const auto& a : agent_list)
    agents += fmt::format("{:<10} CV {:<4} MV {:<4} {:<6} priority {:<4} request {:>6} %  mode {}\n",
                          str(a.value("name", nlohmann::json())), str(a.value("cv", nlohmann::json())),
                          str(a.value("mv", nlohmann::json())), str(a.value("selector", nlohmann::json())),
                          str(a.value("priority", nlohmann::json())), num(a.value("proposal", nlohmann::json()), "{:.1f}"),
                          str(a.value("mode", nlohmann::json())));
  p.text(kCvs, trim(cvs));
  p.text(kMvs, trim(mvs));
  p.text(kTunables, tun);
  p.text(kRegime, str(snap.value("regime", nlohmann::json()), "none yet"));
  p.text(kAgents, trim(agents));

  nlohmann::json tunable_names = nlohmann::json::array();
  for (const auto& t : tunables_) tunable_names.push_back(t.name);
  const nlohmann::json request = {
      {"messages", nlohmann::json::array({{{"role", "system"}, {"content", system_text_}},
                                          {{"role", "user"}, {"content", state_.render(p)}}})},
      {"schema", schema_},
      {"schema_name", "supervisor_output"},
      {"tool_description", "Return the supervisor's regime and parameters."},
      {"max_tokens", max_tokens_},
      {"context",
       {{"kind", "supervisor"},
        {"snapshot", snap},
        {"classification", rules_.spec()},
        {"regime_field", regime_field_},
        {"tunables", tunable_names},
        {"rationale_max", rationale_max_}}}};
  ++calls_;
  const arcmas_llm_reply2 reply = host_.call_llm(backend_, request.dump());
  const std::string text = reply.text ? reply.text : "";
  const std::string error = reply.error ? reply.error : "";
  last_ = Last{};
  last_.latency_s = reply.latency_s;
  last_.attempts = reply.attempts;
  if (reply.request_hash) last_.request_hash = reply.request_hash;
  if (reply.status == ARCMAS_FATAL)
    throw std::runtime_error("llm_supervisor: backend '" + backend_ + "' failed and the run cannot go on: " + error);
  if (reply.status != ARCMAS_OK) {
    ++failed_;
    last_.fallback_reason = "backend";
    last_.error = sdk::llm::valid_utf8(error);
    return keep("no answer from backend '" + backend_ + "': " + (last_.error.empty() ? "no reason given" : last_.error));
  }
  std::string why;
  auto answer = read_answer(text, why);
  if (!answer) {
    ++invalid_;
    last_.fallback_reason = why.substr(0, why.find(':'));
    last_.error = why;
    return keep("invalid answer (" + why + ")");
  }
  return *answer;
}

nlohmann::json LlmSupervisor::record() const {
  nlohmann::json r = {{"request_hash", last_.request_hash}, {"latency_s", last_.latency_s}, {"attempts", last_.attempts}};
  if (!last_.fallback_reason.empty()) r["fallback_reason"] = last_.fallback_reason;
  if (!last_.error.empty()) r["error"] = last_.error;
  return r;
}

nlohmann::json LlmSupervisor::counters() const {
  return {{"supervisor_llm_calls", calls_}, {"supervisor_invalid_answers", invalid_}, {"supervisor_backend_failures", failed_}};
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::LlmSupervisor, "llm_supervisor", "0.1.0", llm_supervisor_param_schema)
