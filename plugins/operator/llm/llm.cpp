#include "llm.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

// GCC 12 reports a spurious -Wrestrict inside valijson's JSON pointer code
// (std::string::replace inlined at -O2 and up); it is not a real overlap.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <fstream>
#include <sstream>

#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "llm_schema.hpp"
#include "operator_output_schema.hpp"

namespace arcmas::plugins {

namespace {

// The shared system message. It carries no identity: every agent sends the
// same bytes, so a backend can cache this prefix across agents.
const std::string kSystem =
    "You are one of several operator agents that together keep the climate of a dairy cow "
    "barn within safe limits.\n"
    "\n"
    "PLANT\n"
    "Two quantities are measured: C, the CO2 concentration in ppm, and T, the air "
    "temperature in degC. Two actuators are set in percent, 0 to 100: the ventilation fan "
    "and the heater. More fan replaces barn air with outdoor air, which lowers both C and "
    "T. More heater raises T and leaves C alone.\n"
    "\n"
    "YOUR ROLE\n"
    "Each agent guards exactly one constraint on one measurement (for example a lower "
    "limit on T, or an upper limit on C) and requests a value for exactly one actuator. "
    "You do not set the actuator. A separate orchestrator combines the requests of all "
    "agents through a fixed priority chain of MIN and MAX selectors, so your request only "
    "takes effect while your constraint is the one that binds.\n"
    "\n"
    "BINDING DIRECTION\n"
    "Your identity message gives u_idle, the request that leaves the actuator to the other "
    "agents, and u_saturate, your strongest request. If u_saturate is above u_idle, your "
    "constraint is satisfied by a large MV: push the MV up when it is violated. If "
    "u_saturate is below u_idle, it is satisfied by a small MV: push the MV down when it "
    "is violated.\n"
    "\n"
    "REGIMES\n"
    "v is the signed distance from your setpoint, positive on the unsafe side; PB is your "
    "proportional band.\n"
    "- IDLE (v < -PB/2): the constraint holds with margin; the request is u_idle.\n"
    "- ACTIVE (-PB/2 <= v <= PB/2): close to the limit; the request is "
    "u_idle + intensity * (u_saturate - u_idle).\n"
    "- SATURATED (v > PB/2): clearly violated; the request is u_saturate.\n"
    "You choose only the mode and, for ACTIVE, an intensity between 0 and 1 (it is ignored "
    "in the other two modes). The agent's code turns the mode into the numeric request, "
    "adds its memory term, limits how fast the request may change and clips it to 0..100; "
    "never try to compute an actuator value yourself. At each poll a simple rule works out "
    "a recommended mode and a linear intensity alpha from v; they are good defaults.\n"
    "\n"
    "MEMORY\n"
    "The code integrates the violation over time (e_int) and adds the resulting term "
    "u_extra to every request; it is already included, so do not compensate for a "
    "lasting offset yourself. When |u_extra| is large, pick a moderate intensity so that "
    "your choice and the memory do not add up to an overreaction.\n"
    "\n"
    "RECENT HISTORY\n"
    "The state message lists the last polls, oldest first: the recommended modes and the "
    "modes you answered as letters (I = IDLE, A = ACTIVE, S = SATURATED, '-' = no valid "
    "answer, '?' = the current poll), the measurements, their peak-to-peak spread and how "
    "often the recommended mode changed. oscillating: true means the loop keeps switching "
    "regimes; then prefer ACTIVE with an intensity of about 0.5 to let it settle.\n"
    "\n"
    "ANSWER FORMAT\n"
    "Reply with a single JSON object and nothing else:\n"
    "{\"mode\": \"IDLE\" | \"ACTIVE\" | \"SATURATED\", \"intensity\": <number from 0 to 1>, "
    "\"rationale\": \"<one sentence, at most 80 characters>\"}";

std::int64_t whole_number(const sdk::Params& p, const std::string& key, std::int64_t fallback,
                          std::int64_t min) {
  if (!p.has(key)) return fallback;
  const double v = p.number(key);
  if (v != std::floor(v) || v < static_cast<double>(min) || v > 1e9)
    throw sdk::ParamError(p.path(key), "expected a whole number >= " + std::to_string(min) +
                                           ", got " + p.raw().at(key).dump());
  return static_cast<std::int64_t>(v);
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

/** The answer text without surrounding blanks and without a Markdown code
 *  fence (```json ... ``` or ``` ... ```) around it. */
std::string unfence(const std::string& text) {
  std::string s = trim(text);
  if (s.rfind("```", 0) != 0) return s;
  const auto eol = s.find('\n');
  if (eol == std::string::npos) return s;  // a single line: leave it to the parser
  s = s.substr(eol + 1);
  const auto close = s.rfind("```");
  if (close != std::string::npos) s = s.substr(0, close);
  return trim(s);
}

bool mentions_timeout(const std::string& error) {
  std::string lower(error);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.find("timeout") != std::string::npos ||
         lower.find("timed out") != std::string::npos;
}

/** @p s with any invalid UTF-8 replaced, so that it can go into a JSON log line. */
std::string valid_utf8(const std::string& s) {
  const std::string quoted =
      nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return nlohmann::json::parse(quoted).get<std::string>();
}

std::string history_letters(const std::deque<char>& letters) {
  return std::string(letters.begin(), letters.end());
}

}  // namespace

const std::string& LlmOperator::system_prompt() { return kSystem; }

const nlohmann::json& LlmOperator::output_schema() {
  static const nlohmann::json schema = nlohmann::json::parse(operator_output_schema_text);
  return schema;
}

LlmOperator::LlmOperator(const sdk::Params& params, const sdk::Context& context,
                         sdk::Host& host)
    : id_(rule::Identity::read(params, context, /*lever_b_default=*/true)),
      law_(id_.law, id_.initial_u),
      host_(host) {
  backend_ = params.string("backend", "operator");
  if (backend_.empty()) throw sdk::ParamError(params.path("backend"), "must not be empty");
  history_n_ = static_cast<std::size_t>(whole_number(params, "history", 12, 2));
  oscillation_flips_ = static_cast<int>(whole_number(params, "oscillation_flips", 5, 1));
  max_tokens_ = whole_number(params, "max_tokens", 200, 1);
  safety_override_ = params.boolean("safety_override", false);
  guard_ = params.boolean("guard", true);
  prev_request_ = id_.initial_u;

  // The answer's schema: the one built in (schemas/operator_output.schema.json
  // at build time), or a file named by output_schema.
  schema_json_ = output_schema();
  if (params.has("output_schema")) {
    const std::string path = params.string("output_schema");
    std::ifstream in(path);
    if (!in) throw sdk::ParamError(params.path("output_schema"), "cannot read '" + path + "'");
    std::stringstream text;
    text << in.rdbuf();
    try {
      schema_json_ = nlohmann::json::parse(text.str());
    } catch (const std::exception& e) {
      throw sdk::ParamError(params.path("output_schema"),
                            "'" + path + "' does not parse as JSON: " + e.what());
    }
  }
  // Each instance compiles its own copy, so agents polled in parallel share
  // nothing mutable.
  schema_ = std::make_unique<valijson::Schema>();
  valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
  valijson::adapters::NlohmannJsonAdapter adapter(schema_json_);
  try {
    parser.populateSchema(adapter, *schema_);
  } catch (const std::exception& e) {
    throw sdk::ParamError(params.path("output_schema"), std::string("not a usable JSON Schema: ") + e.what());
  }
}

LlmOperator::~LlmOperator() = default;
LlmOperator::LlmOperator(LlmOperator&&) noexcept = default;
LlmOperator& LlmOperator::operator=(LlmOperator&&) noexcept = default;

nlohmann::json LlmOperator::describe() const {
  return {{"log", "every_poll"}, {"concurrent", true}};
}

std::string LlmOperator::identity_text(double sp) const {
  const auto& s = id_.law;
  const bool up = s.u_saturate > s.u_idle;
  const char* relation = s.constraint == rule::Constraint::lower ? ">=" : "<=";
  std::string out;
  out += "AGENT IDENTITY\n";
  out += fmt::format("  name              : {}\n", id_.name);
  out += id_.unit.empty() ? fmt::format("  controlled CV     : {}\n", id_.cv)
                          : fmt::format("  controlled CV     : {} [{}]\n", id_.cv, id_.unit);
  out += fmt::format("  manipulated MV    : {}\n", id_.mv_label);
  out += fmt::format("  setpoint          : {} {}\n", sp, id_.unit);
  out += fmt::format("  constraint        : {} {} {} {}  (safe side; satisfied by a {} MV)\n",
                     id_.cv, relation, sp, id_.unit, up ? "large" : "small");
  out += fmt::format("  binding direction : push MV {} when violated\n", up ? "UP" : "DOWN");
  out += fmt::format("  PB                : {} {}\n", s.pb, id_.unit);
  out += fmt::format("  u_idle            : {} %\n", s.u_idle);
  out += fmt::format("  u_saturate        : {} %\n", s.u_saturate);
  out += "Answer every state message that follows with one JSON object as specified.";
  return out;
}

std::string LlmOperator::state_text(SimTime t_us, const rule::Step& s, double trend,
                                    double binding_s, int flips, bool oscillating) const {
  const auto& law = id_.law;
  const std::string& unit = id_.unit;
  const double half = law.pb / 2.0;
  const char* zone = s.mode == rule::kIdle        ? "below band"
                     : s.mode == rule::kSaturated ? "above band"
                                                  : "inside band";
  std::string out;
  // These lines are read by machines too (the offline "emulated" backend
  // parses them): keep the labels, the indent and the spacing as they are.
  out += fmt::format("CURRENT STATE  (t = {} s)\n", t_us / kMicrosPerSecond);
  out += fmt::format("  measurement = {:.2f} {}\n", s.y, unit);
  out += fmt::format("  setpoint    = {:.2f} {}\n", s.sp, unit);
  out += fmt::format(
      "  v           = {:+.3f} {} (positive = unsafe side), trend = {:+.3f} {}/min\n", s.v,
      unit, trend, unit);
  out += fmt::format(
      "  zone        : |v| = {:.3f} vs PB/2 = {:.3f}, {} (linear alpha = {:.4f})\n",
      std::abs(s.v), half, zone, s.alpha);
  out += fmt::format("  recommended mode (from rule)  : {}\n", rule::mode_name(s.mode));
  out += fmt::format("  previous u_request  = {:.2f} %\n", prev_request_);
  out += fmt::format("  applied MV          = {:.2f} %\n", law_.u_prev());
  out += "\n";
  out += "MEMORY\n";
  out += fmt::format("  binding duration  : {:.0f} s continuous on the unsafe side\n",
                     binding_s);
  out += fmt::format("  integrated drift  : e_int = {:.3f} {}*s\n", s.e_int, unit);
  out += fmt::format("  u_extra applied  : {:+.2f} %  (already added; Ti = {} s)\n", s.u_extra,
                     law.lever_b ? law.Ti : 0.0);
  if (!law.lever_b) out += "  (the integral memory is switched off for this agent)\n";
  out += "\n";

  std::deque<char> rec, ans;
  std::string values;
  double lo = history_.front().y, hi = lo;
  for (std::size_t i = 0; i < history_.size(); ++i) {
    const auto& h = history_[i];
    rec.push_back(rule::mode_letter(h.recommended));
    ans.push_back(i + 1 == history_.size() ? '?' : rule::mode_letter(h.answered));
    values += fmt::format("{}{:.2f}", values.empty() ? "" : " ", h.y);
    lo = std::min(lo, h.y);
    hi = std::max(hi, h.y);
  }
  out += fmt::format("RECENT HISTORY  (last {} polls)\n", history_.size());
  out += fmt::format("  recommended modes : {}\n", history_letters(rec));
  out += fmt::format("  answered modes    : {}\n", history_letters(ans));
  out += fmt::format("  measurements      : {}\n", values);
  out += fmt::format("  peak-to-peak: {:.3f} {}     mode flips: {}\n", hi - lo, unit, flips);
  out += oscillating ? "  oscillating: true\n" : "  oscillating: false\n";
  out += "\n";
  out += fmt::format(
      "Reply with one JSON object {{\"mode\", \"intensity\", \"rationale\"}} and nothing else. "
      "The rule recommends {} (alpha = {:.4f}); keep to it unless the memory or the history "
      "gives you a clear reason not to.",
      rule::mode_name(s.mode), s.alpha);
  return out;
}

std::optional<LlmOperator::Answer> LlmOperator::parse_answer(const std::string& text,
                                                            std::string& reason,
                                                            std::string& detail) const {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(unfence(text));
  } catch (const nlohmann::json::exception& e) {
    reason = "malformed";
    detail = e.what();
    return std::nullopt;
  }
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter target(doc);
  if (!validator.validate(*schema_, target, &results)) {
    reason = "schema";
    valijson::ValidationResults::Error first;
    if (results.popError(first)) {
      std::string where;
      for (const auto& c : first.context) where += c;
      detail = where + ": " + first.description;
    }
    return std::nullopt;
  }
  // What the agent needs of an answer, whatever schema it was validated
  // against: a known mode, an intensity in [0, 1] (only ACTIVE uses it), an
  // optional rationale.
  Answer a;
  a.mode = doc.is_object() && doc.contains("mode") && doc.at("mode").is_string()
               ? rule::mode_code(doc.at("mode").get<std::string>())
               : -1;
  const bool has_intensity = doc.is_object() && doc.contains("intensity") && doc.at("intensity").is_number();
  a.intensity = has_intensity ? doc.at("intensity").get<double>() : 0.0;
  if (a.mode < 0 || !(a.intensity >= 0.0 && a.intensity <= 1.0) || (a.mode == rule::kActive && !has_intensity)) {
    reason = "schema";
    detail = "the answer needs mode IDLE, ACTIVE or SATURATED and an intensity in [0, 1]";
    return std::nullopt;
  }
  if (doc.contains("rationale") && doc.at("rationale").is_string()) a.rationale = doc.at("rationale").get<std::string>();
  return a;
}

double LlmOperator::lever_a(const Answer& a) const {
  const auto& s = id_.law;
  switch (a.mode) {
    case rule::kIdle:
      return s.u_idle;
    case rule::kSaturated:
      return s.u_saturate;
    default:
      return s.u_idle + a.intensity * (s.u_saturate - s.u_idle);
  }
}

sdk::Proposal LlmOperator::propose(const sdk::Observation& obs) {
  const double y = obs[id_.cv_index];
  const double sp = id_.sp.value(obs.signals);
  if (!std::isfinite(y) || !std::isfinite(sp))
    throw std::runtime_error("llm '" + id_.name + "': measurement or setpoint is not finite");

  // a) The rule quantities, exactly as the rule operator computes them.
  const rule::Step s = law_.poll(y, sp);
  const double u_rule = law_.finish(s.u_A);
  const double dt = id_.law.dt;
  const double trend = have_prev_y_ ? (y - prev_y_) / dt * 60.0 : 0.0;
  if (s.v > 0.0) {
    if (!unsafe_since_) unsafe_since_ = obs.t_us;
  } else {
    unsafe_since_.reset();
  }
  const double binding_s = unsafe_since_ ? to_seconds(obs.t_us - *unsafe_since_) : 0.0;

  // b) Lever D. The flips are counted on the modes the rule recommended,
  // not on the modes the LLM answered. This is our reading of the source:
  // counted on the answers, an agent that overrides the rule could keep its
  // own oscillation flag raised (or lowered) by the answers it gives.
  history_.push_back(HistoryEntry{s.mode, -1, y});
  while (history_.size() > history_n_) history_.pop_front();
  int flips = 0;
  for (std::size_t i = 1; i < history_.size(); ++i)
    if (history_[i].recommended != history_[i - 1].recommended) ++flips;
  const bool oscillating = flips >= oscillation_flips_;

  // c) The request.
  const nlohmann::json request = {
      {"messages",
       nlohmann::json::array(
           {{{"role", "system"}, {"content", kSystem}},
            {{"role", "user"}, {"content", identity_text(sp)}},
            {{"role", "assistant"}, {"content", "Understood."}},
            {{"role", "user"},
             {"content", state_text(obs.t_us, s, trend, binding_s, flips, oscillating)}}})},
      {"schema", schema_json_},
      {"schema_name", "operator_output"},
      {"max_tokens", max_tokens_}};
  last_request_ = request.dump();
  ++llm_polls_;
  const arcmas_llm_reply reply = host_.call_llm(backend_, last_request_);
  // The reply's strings live only until the next call: copy them now.
  const std::string text = reply.text ? reply.text : "";
  const std::string error = reply.error ? reply.error : "";

  Last L;
  L.t = obs.t_s();
  L.step = s;
  L.latency_s = reply.latency_s;
  L.attempts = reply.attempts;
  if (reply.request_hash && *reply.request_hash) L.request_hash = std::string(reply.request_hash);
  L.flips = flips;
  L.oscillating = oscillating;

  // d) The answer.
  std::string reason;
  if (reply.status == ARCMAS_FATAL)
    throw std::runtime_error(fmt::format("llm '{}': backend '{}' failed and the run cannot go on: {}",
                                         id_.name, backend_, error.empty() ? "no reason given" : error));
  if (reply.status != ARCMAS_OK) {
    L.error = valid_utf8(error);
    reason = mentions_timeout(L.error) ? "timeout" : (L.error.empty() ? "backend error" : L.error);
  } else {
    std::string detail;
    L.answer = parse_answer(text, reason, detail);
    L.error = valid_utf8(detail);
    if (!L.answer && reason == "schema") ++schema_failures_;
  }

  // e) Lever A, or f) the fall-through to the rule proposal.
  double u = u_rule;
  int mode = s.mode;
  if (L.answer) {
    u = law_.finish(lever_a(*L.answer));
    law_.note_request(lever_a(*L.answer));
    mode = L.answer->mode;
    history_.back().answered = L.answer->mode;
  } else {
    L.fallback = true;
    L.fallback_reason = reason;
    ++fallthroughs_;
    // The reason, and the backend's or the parser's own words when they add to it.
    std::string why = reason;
    if (!L.error.empty() && L.error != reason)
      why = L.error.rfind(reason, 0) == 0 ? L.error : reason + ": " + L.error;
    host_.warn(fmt::format("{}: t = {} s: no usable answer from backend '{}' ({}); "
                           "proposing the rule value {:.2f} %",
                           id_.name, obs.t_us / kMicrosPerSecond, backend_, why, u_rule));
  }

  // g) The guard of a safety override: the rule value (with the memory
  // term) whatever the answer said; the answer is still logged.
  // A difference under 0.01 % is the rounding of a faithful answer (the
  // prompt shows alpha to four decimals), not an override.
  constexpr double kGuardTolerance = 0.01;
  if (safety_override_ && guard_) {
    if (std::abs(u_rule - u) > kGuardTolerance) {
      L.guard_applied = true;
      ++guard_overrides_;
      host_.info(fmt::format("{}: t = {} s: guard replaced the answered {:.2f} % ({}) by the "
                             "rule value {:.2f} %",
                             id_.name, obs.t_us / kMicrosPerSecond, u,
                             rule::mode_name(mode), u_rule));
    }
    u = u_rule;
    mode = s.mode;
    law_.note_request(s.u_A);  // the guarded request is the rule's own
  }

  L.u_request = u;
  last_ = std::move(L);
  prev_request_ = u;
  prev_y_ = y;
  have_prev_y_ = true;
  return sdk::Proposal{u, mode, rule::mode_name(mode)};
}

void LlmOperator::applied(SimTime, double u_applied) { law_.track(u_applied); }

nlohmann::json LlmOperator::record() const {
  const auto& L = last_;
  const auto& s = L.step;
  nlohmann::json r = {{"t", L.t},
                      {"y", s.y},
                      {"sp", s.sp},
                      {"v", s.v},
                      {"recommended_mode", rule::mode_name(s.mode)},
                      {"mode", nullptr},
                      {"intensity", nullptr},
                      {"u_request", L.u_request},
                      {"u_extra", s.u_extra},
                      {"e_int", s.e_int},
                      {"rationale", nullptr},
                      {"fallback", L.fallback},
                      {"fallback_reason", nullptr},
                      {"guard_applied", L.guard_applied},
                      {"latency_s", L.latency_s},
                      {"request_hash", nullptr},
                      {"attempts", L.attempts},
                      {"flips", L.flips},
                      {"oscillating", L.oscillating}};
  if (L.answer) {
    r["mode"] = rule::mode_name(L.answer->mode);
    r["intensity"] = L.answer->intensity;
    r["rationale"] = L.answer->rationale;
  }
  if (L.fallback_reason) r["fallback_reason"] = *L.fallback_reason;
  if (!L.error.empty()) r["error"] = L.error;
  if (L.request_hash) r["request_hash"] = *L.request_hash;
  return r;
}

nlohmann::json LlmOperator::counters() const {
  return {{"llm_polls", llm_polls_},
          {"fallthroughs", fallthroughs_},
          {"schema_failures", schema_failures_},
          {"guard_overrides", guard_overrides_}};
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::LlmOperator, "llm", "0.1.0", llm_param_schema)
