#include "llm_monolith.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "llm_monolith_schema.hpp"
#include "arcmas/toolkit/bounded_json.hpp"

namespace arcmas::plugins {

namespace {

using Kind = sdk::PromptFields::Kind;

// Slots: the system's first, then the state's own (the state template may
// use both).
enum Slot : std::size_t {
  kActuators,
  kConstraintList,
  kAnswerFields,
  kAnswerExample,
  kRationaleMax,
  kLlmPeriodS,
  kHistorySize,
  kSystemCount,
  kT = kSystemCount,
  kTHours,
  kMeasurements,
  kConstraintsNow,
  kDefaults,
  kPrevious,
  kHistory,
  kStateCount
};

sdk::PromptFields make_fields(bool state) {
  sdk::PromptFields f = {
      {"actuators", Kind::text},       // one line per MV: name, label, range, unit, what it does
      {"constraints", Kind::text},     // by rank: name, label, the bound (its signal when scheduled), helping moves
      {"answer_fields", Kind::text},   // the answer's fields, comma-separated
      {"answer_example", Kind::text},  // a JSON line showing the answer's shape
      {"rationale_max", Kind::integer},
      {"llm_period_s", Kind::number},   // time between two calls
      {"history_size", Kind::integer},  // earlier calls shown in each state message
  };
  if (state) {
    f.add("t", Kind::integer);             // simulated time [whole s]
    f.add("t_h", Kind::number);            // the same in hours
    f.add("measurements", Kind::text);     // one line per measured CV
    f.add("constraints_now", Kind::text);  // by rank, each with its bound now and its state (held / violated by)
    f.add("defaults", Kind::text);         // one line per MV: its default now
    f.add("previous", Kind::text);         // the command held now, per MV
    f.add("history", Kind::text);          // one line per earlier call, oldest first; "none yet" before
  }
  return f;
}

constexpr int kInitElement = 0;
constexpr int kSelfElement = 1;

}  // namespace

const sdk::PromptFields& LlmMonolith::system_fields() {
  static const sdk::PromptFields f = make_fields(false);
  return f;
}
const sdk::PromptFields& LlmMonolith::state_fields() {
  static const sdk::PromptFields f = make_fields(true);
  if (f.size() != kStateCount) throw std::logic_error("llm_monolith: the prompt fields and their slots disagree");
  return f;
}

nlohmann::json LlmMonolith::answer_schema(const std::vector<std::string>& mv_names, std::int64_t rationale_max) {
  nlohmann::ordered_json props;
  nlohmann::json required = nlohmann::json::array();
  for (const auto& m : mv_names) {
    // Whole percent of the MV's range: bounds a server's grammar enforces.
    props[m] = {{"type", "integer"}, {"minimum", 0}, {"maximum", 100}, {"description", "percent of the range of " + m}};
    required.push_back(m);
  }
  props["rationale"] = {{"type", "string"}, {"maxLength", rationale_max}, {"description", "one short sentence"}};
  required.push_back("rationale");
  return {{"type", "object"}, {"additionalProperties", false}, {"required", required}, {"properties", nlohmann::json::parse(props.dump())}};
}

LlmMonolith::LlmMonolith(const sdk::Params& params, const sdk::Context& context, sdk::Host& host) : host_(host) {
  name_ = context.name();
  backend_ = params.string("backend", "monolith");
  llm_period_ = params.duration("llm_period", 60 * kMicrosPerSecond);
  const SimTime period = static_cast<SimTime>(std::llround(context.period_s() * kMicrosPerSecond));
  if (llm_period_ <= 0 || period <= 0 || llm_period_ % period != 0)
    throw sdk::ParamError(params.path("llm_period"),
                          fmt::format("must be a positive multiple of the controller's period ({} s)", context.period_s()));
  history_size_ = static_cast<std::size_t>(params.integer("history", 3, 0, 50));
  rationale_max_ = params.integer("rationale_max", 240, 1, 10000);
  max_tokens_ = params.integer("max_tokens", 300, 1, 1000000);

  // Every MV of the plant, in its input order.
  const sdk::Params mv_params = params.child("mvs");
  const auto plant_mvs = context.mvs();
  for (const auto& [name, unused] : mv_params.raw().items())
    if (std::find(plant_mvs.begin(), plant_mvs.end(), name) == plant_mvs.end())
      throw sdk::ParamError(mv_params.path(name), "unknown MV '" + name + "'; the plant's MVs are " +
                                                      fmt::format("{}", fmt::join(plant_mvs, ", ")));
  for (const auto& name : plant_mvs) {
    if (!mv_params.has(name))
      throw sdk::ParamError(mv_params.path(name), "MV '" + name + "' is missing: the monolith sets every MV");
    const sdk::Params p = mv_params.child(name);
    Mv m;
    m.name = name;
    m.label = p.string("label", "");
    // The range and unit the plant gives the MV, unless the architecture
    // narrows the range (never widens it: the plant's range is physical).
    const sdk::Context::MvInfo plant_mv = context.mv_info(name);
    m.unit = p.string("unit", plant_mv.unit);
    m.effect = p.string("effect", "");
    m.lo = plant_mv.min;
    m.hi = plant_mv.max;
    if (p.has("range")) {
      m.lo = p.raw().at("range").at(0).get<double>();
      m.hi = p.raw().at("range").at(1).get<double>();
      if (!(m.lo < m.hi) || !std::isfinite(m.lo) || !std::isfinite(m.hi))
        throw sdk::ParamError(p.path("range"), fmt::format("expected [lo, hi] with lo < hi, got [{}, {}]", m.lo, m.hi));
      if (m.lo < plant_mv.min || m.hi > plant_mv.max)
        throw sdk::ParamError(p.path("range"), fmt::format("[{}, {}] reaches outside the plant's range of '{}', [{}, {}]",
                                                           m.lo, m.hi, name, plant_mv.min, plant_mv.max));
    }
    m.default_value = sdk::SignalValue(p, "default", "", context);
    mvs_.push_back(std::move(m));
    command_.push_back(context.initial_mv(name));
  }

  // Every measured CV, in signal order, shown as the params say.
  const sdk::Params cv_params = params.has("cvs") ? params.child("cvs") : sdk::Params(nlohmann::json::object(), params.path("cvs"));
  const auto measured = context.cvs();
  for (const auto& [name, unused] : cv_params.raw().items())
    if (std::find(measured.begin(), measured.end(), name) == measured.end())
      throw sdk::ParamError(cv_params.path(name), "'" + name + "' is not a measured CV; the measured CVs are " +
                                                      fmt::format("{}", fmt::join(measured, ", ")));
  for (const auto& name : measured) {
    Cv c;
    c.name = name;
    c.signal = context.signal_index(name, params.path("cvs"));
    // Unit and format as the plant gives them, unless the params say.
    const sdk::Context::SignalInfo info = context.signal_info(name);
    c.unit = info.unit;
    c.format = "{:" + info.format + "}";
    if (cv_params.has(name)) {
      const sdk::Params p = cv_params.child(name);
      c.label = p.string("label", "");
      c.unit = p.string("unit", c.unit);
      if (p.has("decimals")) c.format = fmt::format("{{:.{}f}}", p.integer("decimals", 2, 0, 12));
    }
    cvs_.push_back(std::move(c));
  }

  // The constraints, by rank.
  std::set<int> ranks;
  std::set<std::string> names;
  for (const sdk::Params& p : params.list("constraints")) {
    Constraint c;
    c.name = p.string("name");
    if (!names.insert(c.name).second) throw sdk::ParamError(p.path("name"), "duplicate constraint '" + c.name + "'");
    c.rank = static_cast<int>(p.integer("rank", 1, 1, 1000));
    if (!ranks.insert(c.rank).second)
      throw sdk::ParamError(p.path("rank"), fmt::format("rank {} is taken by another constraint; ranks are distinct", c.rank));
    c.label = p.string("label", "");
    c.note = p.string("note", "");
    const std::string cv = p.string("cv");
    const auto it = std::find_if(cvs_.begin(), cvs_.end(), [&](const Cv& x) { return x.name == cv; });
    if (it == cvs_.end())
      throw sdk::ParamError(p.path("cv"), "'" + cv + "' is not a measured CV; the measured CVs are " +
                                              fmt::format("{}", fmt::join(measured, ", ")));
    c.cv = static_cast<std::size_t>(it - cvs_.begin());
    c.upper = p.string("side") == "upper";
    c.bound = sdk::SignalValue(p, "bound", "", context);
    c.band = p.positive("band");
    const sdk::Params helps = p.child("mvs");
    for (const auto& [mv, dir] : helps.raw().items()) {
      const auto m = std::find(plant_mvs.begin(), plant_mvs.end(), mv);
      if (m == plant_mvs.end())
        throw sdk::ParamError(helps.path(mv), "unknown MV '" + mv + "'; the plant's MVs are " +
                                                  fmt::format("{}", fmt::join(plant_mvs, ", ")));
      c.helps.emplace_back(static_cast<std::size_t>(m - plant_mvs.begin()), dir.get<std::string>() == "raise");
    }
    constraints_.push_back(std::move(c));
  }
  std::stable_sort(constraints_.begin(), constraints_.end(),
                   [](const Constraint& a, const Constraint& b) { return a.rank < b.rank; });

  schema_ = answer_schema(plant_mvs, rationale_max_);

  if (!params.has("prompts")) throw sdk::ParamError(params.path("prompts"), "missing required parameter");
  const sdk::Params prompts = params.child("prompts");
  const sdk::PromptTemplate system = sdk::prompt_template(prompts, "system", context, system_fields());
  state_ = sdk::prompt_template(prompts, "state", context, state_fields());

  // The static part: the same bytes at every call.
  std::string actuators, list, fields, example = "{";
  for (const auto& m : mvs_) {
    const std::string unit = m.unit.empty() ? "" : " " + m.unit;
    const bool plain_percent = m.unit == "%" && m.lo == 0 && m.hi == 100;
    actuators += fmt::format("- {}{}: from {} to {}{}; answer a whole percent of that range{}{}\n", m.name,
                             m.label.empty() ? "" : " (" + m.label + ")", m.lo, m.hi, unit,
                             plain_percent ? "" : fmt::format(" (0 = {}{}, 100 = {}{})", m.lo, unit, m.hi, unit),
                             m.effect.empty() ? "" : ". " + m.effect);
    fields += m.name + ", ";
    example += fmt::format("\"{}\": <0-100>, ", m.name);
  }
  fields += "rationale";
  example += "\"rationale\": \"<one sentence>\"}";
  for (const auto& c : constraints_) {
    const Cv& cv = cvs_[c.cv];
    const std::string bound = c.bound.from_signal()
                                  ? "a bound given at each step (" + c.bound.signal() + ")"
                                  : fmt::format("{}{}", format_cv(cv, c.bound.value(nullptr)), "");
    std::string helps;
    for (const auto& [m, raise] : c.helps)
      helps += (helps.empty() ? "" : ", ") + std::string(raise ? "raise " : "lower ") + mvs_[m].name +
               (mvs_[m].label.empty() ? "" : " (" + mvs_[m].label + ")");
    list += fmt::format("{}. {}{}: {} {} {}; helps: {}{}\n", c.rank, c.name, c.label.empty() ? "" : " [" + c.label + "]",
                        cv.name, c.upper ? "<=" : ">=", bound, helps, c.note.empty() ? "" : "; " + c.note);
  }
  sdk::PromptValues s(system_fields());
  for (auto* p : {&s, &values_}) {
    p->text(kActuators, sdk::llm::trim(actuators));
    p->text(kConstraintList, sdk::llm::trim(list));
    p->text(kAnswerFields, fields);
    p->text(kAnswerExample, example);
    p->integer(kRationaleMax, rationale_max_);
    p->number(kLlmPeriodS, static_cast<double>(llm_period_) / kMicrosPerSecond);
    p->integer(kHistorySize, static_cast<std::int64_t>(history_size_));
  }
  system_text_ = system.render(s);
}

// llm_period_s: it asks its LLM less often than it steps; the host's
// estimate of a run's LLM calls reads it.
nlohmann::json LlmMonolith::describe() const {
  return {{"elements", {"init", name_}}, {"llm_period_s", static_cast<double>(llm_period_) / kMicrosPerSecond}};
}

std::string LlmMonolith::format_cv(const Cv& cv, double v) const {
  return fmt::format(fmt::runtime(cv.format), v) + (cv.unit.empty() ? "" : " " + cv.unit);
}

std::string LlmMonolith::bound_text(const Constraint& c, const double* signals) const {
  const Cv& cv = cvs_[c.cv];
  const double y = signals[cv.signal];
  const double b = c.bound.value(signals);
  const double past = c.upper ? y - b : b - y;
  return fmt::format("{}. {}: {} {} {} (now {}: {})", c.rank, c.name, cv.name, c.upper ? "<=" : ">=", format_cv(cv, b),
                     format_cv(cv, y), past > 0 ? "violated by " + format_cv(cv, past) : "met");
}

std::string LlmMonolith::commands_text(const std::vector<double>& command) const {
  std::string out;
  for (std::size_t m = 0; m < mvs_.size(); ++m) {
    const Mv& mv = mvs_[m];
    const bool plain_percent = mv.unit == "%" && mv.lo == 0 && mv.hi == 100;
    out += (out.empty() ? "" : ", ") + fmt::format("{} = {:.1f} %", mv.name, mv.percent(command[m]));
    if (!plain_percent) out += fmt::format(" ({:.4g}{})", command[m], mv.unit.empty() ? "" : " " + mv.unit);
  }
  return out;
}

void LlmMonolith::call(const sdk::ArbitrationInput& in) {
  const double* sig = in.signals;
  auto& p = values_;
  p.integer(kT, in.t_us / kMicrosPerSecond);
  p.number(kTHours, static_cast<double>(in.t_us) / kMicrosPerSecond / 3600.0);
  std::string measurements, now, defaults, history;
  for (const auto& cv : cvs_)
    measurements += fmt::format("{}{} = {}\n", cv.name, cv.label.empty() ? "" : " (" + cv.label + ")",
                                format_cv(cv, sig[cv.signal]));
  for (const auto& c : constraints_) now += bound_text(c, sig) + "\n";
  for (const auto& m : mvs_) {
    const double d = m.default_value.value(sig);
    defaults += fmt::format("{}{} default now {:.1f} %{}\n", m.name, m.label.empty() ? "" : " (" + m.label + ")",
                            m.percent(d), m.unit == "%" && m.lo == 0 && m.hi == 100 ? "" : fmt::format(" ({:.4g})", d));
  }
  for (const auto& h : history_) {
    std::string ys;
    for (std::size_t i = 0; i < cvs_.size(); ++i)
      ys += (ys.empty() ? "" : ", ") + cvs_[i].name + " = " + format_cv(cvs_[i], h.y[i]);
    history += fmt::format("t = {} s: {} -> {}\n", h.t / kMicrosPerSecond, ys, commands_text(h.command));
  }
  p.text(kMeasurements, sdk::llm::trim(measurements));
  p.text(kConstraintsNow, sdk::llm::trim(now));
  p.text(kDefaults, sdk::llm::trim(defaults));
  p.text(kPrevious, commands_text(command_));
  p.text(kHistory, history.empty() ? "none yet" : sdk::llm::trim(history));
  const std::string state_text = state_.render(p);

  // The same content as data, for a stand-in that reads no text.
  nlohmann::json cv_data = nlohmann::json::object(), constraint_data = nlohmann::json::array(),
                 mv_data = nlohmann::json::array();
  for (const auto& cv : cvs_) cv_data[cv.name] = sig[cv.signal];
  for (const auto& c : constraints_) {
    nlohmann::json helps = nlohmann::json::object();
    for (const auto& [m, raise] : c.helps) helps[mvs_[m].name] = raise ? "raise" : "lower";
    constraint_data.push_back({{"name", c.name}, {"rank", c.rank}, {"cv", cvs_[c.cv].name}, {"side", c.upper ? "upper" : "lower"}, {"bound", c.bound.value(sig)}, {"band", c.band}, {"mvs", helps}});
  }
  for (std::size_t m = 0; m < mvs_.size(); ++m)
    mv_data.push_back({{"name", mvs_[m].name}, {"lo", mvs_[m].lo}, {"hi", mvs_[m].hi}, {"default", mvs_[m].default_value.value(sig)}, {"previous", command_[m]}});
  const nlohmann::json request = {
      {"messages", nlohmann::json::array({{{"role", "system"}, {"content", system_text_}},
                                          {{"role", "user"}, {"content", state_text}}})},
      {"schema", schema_},
      {"schema_name", "controller_output"},
      {"tool_description", "Return one command per actuator and a one-sentence rationale."},
      {"max_tokens", max_tokens_},
      {"context",
       {{"kind", "monolith"},
        {"cvs", cv_data},
        {"constraints", constraint_data},
        {"mvs", mv_data},
        {"rationale_max", rationale_max_}}}};

  ++calls_;
  const arcmas_llm_reply2 reply = host_.call_llm(backend_, request.dump());
  last_ = Last{};
  last_.t = in.t_us;
  last_.state = state_text;
  last_.latency_s = reply.latency_s;
  last_.attempts = reply.attempts;
  if (reply.request_hash) last_.request_hash = reply.request_hash;
  const std::string text = reply.text ? reply.text : "";
  const std::string error = reply.error ? reply.error : "";
  if (reply.status == ARCMAS_FATAL)
    throw std::runtime_error("llm_monolith: backend '" + backend_ + "' failed and the run cannot go on: " + error);

  std::optional<std::vector<double>> percent;
  sdk::llm::Reason reason = sdk::llm::kTransport;
  std::string why;
  if (reply.status != ARCMAS_OK) {
    why = sdk::llm::valid_utf8(error.empty() ? "no reason given" : error);
    reason = sdk::llm::reason_of(reply);  // the code the host passes on
  } else {
    last_.answer = sdk::llm::valid_utf8(text);
    percent = read_answer(text, reason, why, last_.rationale);
    if (!percent) ++schema_failures_;
  }
  if (percent) {
    last_.percent = *percent;
    for (std::size_t m = 0; m < mvs_.size(); ++m) command_[m] = mvs_[m].value((*percent)[m]);
    answered_ = true;
  } else {
    ++fallthroughs_;
    ++by_reason_[reason];
    last_.fallback_reason = sdk::llm::kReasons[reason];
    last_.error = why;
  }
  // The history shows what was measured at each call and the command it left.
  Past past{in.t_us, {}, command_};
  for (const auto& cv : cvs_) past.y.push_back(sig[cv.signal]);
  history_.push_back(std::move(past));
  while (history_.size() > history_size_) history_.pop_front();
}

std::optional<std::vector<double>> LlmMonolith::read_answer(const std::string& text, sdk::llm::Reason& reason,
                                                            std::string& why, std::string& rationale) const {
  nlohmann::json a;
  try {
    a = sdk::parse_bounded_json(sdk::llm::unfence(text));
  } catch (const std::exception& e) {
    reason = sdk::llm::kMalformedJson;
    why = std::string("malformed_json: ") + e.what();
    return std::nullopt;
  }
  reason = sdk::llm::kSchema;
  if (!a.is_object()) {
    why = "schema: the answer is not an object";
    return std::nullopt;
  }
  for (const auto& [k, unused] : a.items())
    if (!schema_.at("properties").contains(k)) {
      why = "schema: unknown field '" + sdk::llm::valid_utf8(k) + "'";
      return std::nullopt;
    }
  std::vector<double> percent;
  for (const auto& m : mvs_) {
    if (!a.contains(m.name) || !a.at(m.name).is_number()) {
      why = "schema: '" + m.name + "' must be a whole number from 0 to 100";
      return std::nullopt;
    }
    const double v = a.at(m.name).get<double>();
    if (!std::isfinite(v) || v != std::floor(v)) {
      why = "schema: '" + m.name + "' must be a whole number from 0 to 100";
      return std::nullopt;
    }
    if (v < 0 || v > 100) {
      reason = sdk::llm::kOutOfRange;
      why = fmt::format("out_of_range: '{}' is {}, outside 0..100", m.name, v);
      return std::nullopt;
    }
    percent.push_back(v);
  }
  if (!a.contains("rationale") || !a.at("rationale").is_string() ||
      sdk::llm::utf8_length(a.at("rationale").get<std::string>()) > static_cast<std::size_t>(rationale_max_)) {
    why = fmt::format("schema: 'rationale' must be a string of at most {} characters", rationale_max_);
    return std::nullopt;
  }
  rationale = a.at("rationale").get<std::string>();
  return percent;
}

void LlmMonolith::step(const sdk::ArbitrationInput& in, sdk::ArbitrationOutput& out) {
  called_ = in.t_us % llm_period_ == 0;
  if (called_) call(in);
  for (std::size_t m = 0; m < out.n_mv && m < command_.size(); ++m) {
    out.mv[m] = command_[m];
    out.winner[m] = answered_ ? kSelfElement : kInitElement;
  }
}

nlohmann::json LlmMonolith::record() const {
  nlohmann::json r = {{"state", last_.state}, {"answer", last_.answer}, {"request_hash", last_.request_hash}, {"latency_s", last_.latency_s}, {"attempts", last_.attempts}};
  if (!last_.percent.empty()) {
    nlohmann::json pc = nlohmann::json::object(), cmd = nlohmann::json::object();
    for (std::size_t m = 0; m < mvs_.size(); ++m) {
      pc[mvs_[m].name] = last_.percent[m];
      cmd[mvs_[m].name] = command_[m];
    }
    r["percent"] = pc;
    r["command"] = cmd;
    r["rationale"] = sdk::llm::valid_utf8(last_.rationale);
  } else {
    nlohmann::json cmd = nlohmann::json::object();
    for (std::size_t m = 0; m < mvs_.size(); ++m) cmd[mvs_[m].name] = command_[m];
    r["held"] = cmd;
    r["fallback_reason"] = last_.fallback_reason;
    r["error"] = last_.error;
  }
  return r;
}

nlohmann::json LlmMonolith::counters() const {
  nlohmann::json c = {{"controller_calls", calls_}, {"fallthroughs", fallthroughs_}, {"schema_failures", schema_failures_}};
  for (std::size_t i = 0; i < sdk::llm::kReasons.size(); ++i)
    c[std::string("fallthroughs_") + sdk::llm::kReasons[i]] = by_reason_[i];
  return c;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::LlmMonolith, "llm_monolith", "0.1.0", llm_monolith_param_schema)
