#include "llm.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/dumped_json.hpp"
#include "arcmas/toolkit/llm_failure.hpp"
#include "arcmas/toolkit/prompt_template.hpp"
#include "answering_agent.hpp"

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
#include "plain_answer.hpp"
#include "operator_output_schema.hpp"

namespace arcmas::plugins {

const sdk::PromptFields& LlmOperator::prompt_fields() { return rule::PollContext::fields(); }

namespace {

// Counts above this are typing errors, and they must fit an int.
constexpr std::int64_t kMaxCount = 1'000'000'000;

using sdk::llm::kReasons;
using sdk::llm::reason_of;
using sdk::llm::unfence;
using sdk::llm::valid_utf8;
using namespace sdk::llm;  // the Reason values

}  // namespace

const nlohmann::json& LlmOperator::output_schema() {
  static const nlohmann::json schema = nlohmann::json::parse(operator_output_schema_text);
  return schema;
}

nlohmann::json LlmOperator::answer_schema(bool continuous_target) {
  nlohmann::json schema = output_schema();
  if (!continuous_target) schema["properties"].erase("u_target");
  return schema;
}

LlmOperator::LlmOperator(const sdk::Params& params, const sdk::Context& context,
                         sdk::Host& host)
    : id_(rule::Identity::read(params, context, /*lever_b_default=*/true)),
      law_(id_.law, id_.initial_u),
      host_(host),
      mv_spec_("{:" + id_.mv_format + "}") {
  backend_ = params.string("backend", "operator");
  if (backend_.empty()) throw sdk::ParamError(params.path("backend"), "must not be empty");
  history_n_ = static_cast<std::size_t>(params.integer("history", 12, 2, kMaxCount));
  oscillation_flips_ = static_cast<int>(params.integer("oscillation_flips", 5, 1, kMaxCount));
  max_tokens_ = params.integer("max_tokens", 200, 1, kMaxCount);
  safety_override_ = params.boolean("safety_override", false);
  guard_ = params.boolean("guard", true);
  hysteresis_ = rule::hysteresis_of(params, id_.law.pb);
  continuous_target_ = params.boolean("continuous_target", false);
  // The reply's request_hash goes only into record(): without records the
  // host need not hand it over (it hashes the request off the simulation
  // thread for the cassette instead).
  if (!context.records_kept()) call_flags_ = ARCMAS_LLM_CALL_HASH_UNREAD;
  // A placeholder without a spec prints a value as the plant formats its
  // signal (poll_context.hpp). u_idle is the previous request of an agent
  // that has not yet proposed (rule_law.hpp).
  try {
    poll_ = rule::PollContext(id_, history_n_, oscillation_flips_, safety_override_, law_.u_prev(),
                              rule::PollContext::LeverC{hysteresis_, continuous_target_});
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("llm: the plant's signal format: ") + e.what());
  }

  // The prompt: three templates the architecture declares, named here.
  const sdk::Params prompts = params.child("prompts");
  if (!params.has("prompts"))
    throw sdk::ParamError(params.path("prompts"),
                          "missing required parameter: the names of the system, identity and state templates");
  system_ = sdk::prompt_template(prompts, "system", context, prompt_fields());
  identity_ = sdk::prompt_template(prompts, "identity", context, prompt_fields());
  state_ = sdk::prompt_template(prompts, "state", context, prompt_fields());
  // A template that names no field (the system message, as a rule) gives
  // the same text at every poll.
  auto names_no_field = [](const sdk::PromptTemplate& t) {
    for (std::size_t slot = 0; slot < prompt_fields().size(); ++slot)
      if (t.uses(slot)) return false;
    return true;
  };
  system_text_.constant = names_no_field(system_);
  identity_text_.constant = names_no_field(identity_);
  state_text_.constant = names_no_field(state_);

  // The answer's schema: the one built in (schemas/operator_output.schema.json
  // at build time), or a file named by output_schema.
  schema_json_ = answer_schema(continuous_target_);
  custom_schema_ = params.has("output_schema");
  if (custom_schema_) {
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

std::string LlmOperator::mv_text(double u) const {
  std::string out = fmt::format(fmt::runtime(mv_spec_), u);
  if (!id_.mv_unit.empty()) out += " " + id_.mv_unit;
  return out;
}

LlmOperator::~LlmOperator() = default;
LlmOperator::LlmOperator(LlmOperator&&) noexcept = default;
LlmOperator& LlmOperator::operator=(LlmOperator&&) noexcept = default;

nlohmann::json LlmOperator::describe() const {
  // A poll waits only on its LLM call, which goes through the host: whether
  // it may block is the backend's to say ("may_block": false). "cv": the
  // signal it controls, for a supervisor's view of the agents.
  nlohmann::json d = {{"log", "every_poll"}, {"concurrent", true}, {"may_block", false}, {"cv", id_.cv}};
  // Its side, envelope and request range, for `design check`.
  d.update(rule::describe_envelope(id_.law));
  return d;
}

std::optional<LlmOperator::Answer> LlmOperator::parse_answer(const std::string& text,
                                                             std::size_t& reason,
                                                             std::string& detail) const {
  const double lo = std::min(id_.law.u_idle, id_.law.u_saturate), hi = std::max(id_.law.u_idle, id_.law.u_saturate);
  // The common answer, read without a tree or the validator when the schema
  // is the built-in one (plain_answer.hpp); any other goes the full way.
  if (!custom_schema_)
    if (const auto plain = llm_answer::read_plain_answer(text, continuous_target_);
        plain && (!plain->u_target || (*plain->u_target >= lo && *plain->u_target <= hi))) {
      Answer a;
      a.mode = rule::mode_code(plain->mode);
      a.intensity_pct = plain->intensity;
      a.rationale = std::string(plain->rationale);
      a.u_target = plain->u_target;
      return a;
    }
  nlohmann::json doc;
  try {
    doc = sdk::parse_bounded_json(unfence(text));
  } catch (const sdk::JsonLimitError& e) {
    reason = kMalformedJson;  // too deep or too large to use
    detail = e.what();
    return std::nullopt;
  } catch (const nlohmann::json::out_of_range& e) {
    // A number too large for a double (e.g. an intensity of 123E1231231231)
    // is a value out of range, not broken JSON.
    reason = kOutOfRange;
    detail = e.what();
    return std::nullopt;
  } catch (const nlohmann::json::exception& e) {
    reason = kMalformedJson;
    detail = e.what();
    return std::nullopt;
  }
  // The intensity is a whole percent. An integral number written with a
  // fraction (35.0) is one (JSON Schema says so too); a number outside
  // 0..100 is out of range, whatever else the answer gets wrong.
  if (doc.is_object() && doc.contains("intensity") && doc.at("intensity").is_number_float()) {
    const double x = doc.at("intensity").get<double>();
    if (x >= -1e15 && x <= 1e15 && x == std::floor(x)) doc["intensity"] = static_cast<std::int64_t>(x);
  }
  if (doc.is_object() && doc.contains("intensity") && doc.at("intensity").is_number()) {
    const double x = doc.at("intensity").get<double>();
    if (!(x >= 0.0 && x <= 100.0)) {
      reason = kOutOfRange;
      detail = "intensity " + doc.at("intensity").dump() + " is outside 0..100";
      return std::nullopt;
    }
  }
  // Lever C: the continuous target lies between u_idle and u_saturate.
  if (continuous_target_ && doc.is_object() && doc.contains("u_target") && doc.at("u_target").is_number()) {
    const double x = doc.at("u_target").get<double>();
    if (!(x >= lo && x <= hi)) {
      reason = kOutOfRange;
      detail = fmt::format("u_target {} is outside u_idle..u_saturate ({}..{})", doc.at("u_target").dump(), lo, hi);
      return std::nullopt;
    }
  }
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter target(doc);
  if (!validator.validate(*schema_, target, &results)) {
    reason = kSchema;
    valijson::ValidationResults::Error first;
    if (results.popError(first)) {
      std::string where;
      for (const auto& c : first.context) where += c;
      detail = where + ": " + first.description;
    }
    return std::nullopt;
  }
  // What the agent needs of an answer, whatever schema it was validated
  // against: a known mode, a whole-percent intensity (only ACTIVE uses it),
  // an optional rationale.
  Answer a;
  a.mode = doc.is_object() && doc.contains("mode") && doc.at("mode").is_string()
               ? rule::mode_code(doc.at("mode").get<std::string>())
               : -1;
  const bool has_intensity =
      doc.is_object() && doc.contains("intensity") && doc.at("intensity").is_number_integer();
  a.intensity_pct = has_intensity ? doc.at("intensity").get<int>() : 0;
  if (a.mode < 0 || (a.mode == rule::kActive && !has_intensity)) {
    reason = kSchema;
    detail = "the answer needs mode IDLE, ACTIVE or SATURATED and a whole-percent intensity";
    return std::nullopt;
  }
  if (doc.contains("rationale") && doc.at("rationale").is_string()) a.rationale = doc.at("rationale").get<std::string>();
  if (continuous_target_ && doc.contains("u_target") && doc.at("u_target").is_number())
    a.u_target = doc.at("u_target").get<double>();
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
      return s.u_idle + a.intensity_pct / 100.0 * (s.u_saturate - s.u_idle);
  }
}

bool LlmOperator::may_leave(int mode, double v) const {
  // The zones: IDLE v < -pb/2, ACTIVE -pb/2..pb/2, SATURATED v > pb/2
  // (sdk::band::mode_of).
  const double half = id_.law.pb / 2.0, h = hysteresis_;
  switch (mode) {
    case rule::kIdle:
      return v > -half + h;
    case rule::kSaturated:
      return v < half - h;
    default:
      return v > half + h || v < -half - h;
  }
}

void LlmOperator::QuotedMessage::append(std::string& out, const sdk::PromptTemplate& t,
                                       const sdk::PromptValues& values) {
  if (constant && !quoted.empty()) {
    out += quoted;
    return;
  }
  rendered.clear();
  t.render_into(rendered, values);
  if (quoted.empty() || rendered != text) {
    quoted.clear();
    sdk::append_quoted_json(quoted, rendered);
    text.swap(rendered);
  }
  out += quoted;
}

sdk::Proposal LlmOperator::propose(const sdk::Observation& obs) {
  const double y = obs[id_.cv_index];
  const double sp = id_.sp.value(obs.signals);
  if (!std::isfinite(y) || !std::isfinite(sp))
    throw std::runtime_error("llm '" + id_.name + "': measurement or setpoint is not finite");

  // a) The rule quantities, exactly as the rule operator computes them,
  // b) the trend, the binding time and Lever D's history (poll_context.hpp).
  const rule::Step s = law_.poll(y, sp);
  const double u_rule = law_.finish(s.u_A);
  poll_.poll(obs.t_us, s, law_);
  const int flips = poll_.flips();
  const bool oscillating = poll_.oscillating();
  const sdk::PromptValues& values = poll_.values();

  // c) The request: the three templates rendered, and the values behind
  // their placeholders as data ("context"), which a backend that must not
  // depend on the wording (the emulated stand-in) reads instead.
  // Written as dump() writes the object {context, max_tokens, messages,
  // schema, schema_name} (keys sorted, each message's too), so the host
  // takes it as canonical without parsing it. Lever C's values travel in
  // the context only when it is on: an agent without it sends the very
  // request it always sent (poll_context.hpp).
  if (schema_text_.empty()) schema_text_ = schema_json_.dump();
  std::string& r = last_request_;
  r.assign("{\"context\":");
  poll_.append_context(r);
  r += ",\"max_tokens\":";
  r += std::to_string(max_tokens_);
  r += ",\"messages\":[{\"content\":";
  system_text_.append(r, system_, values);
  r += ",\"role\":\"system\"},{\"content\":";
  identity_text_.append(r, identity_, values);
  r += ",\"role\":\"user\"},{\"content\":\"Understood.\",\"role\":\"assistant\"},{\"content\":";
  state_text_.append(r, state_, values);
  r += ",\"role\":\"user\"}],\"schema\":";
  r += schema_text_;
  r += ",\"schema_name\":\"operator_output\"}";
  ++llm_polls_;
  const arcmas_llm_reply2 reply = host_.call_llm(backend_, last_request_, call_flags_);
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
  std::size_t reason = kTransport;
  if (reply.status == ARCMAS_FATAL)
    throw std::runtime_error(fmt::format("llm '{}': backend '{}' failed and the run cannot go on: {}",
                                         id_.name, backend_, error.empty() ? "no reason given" : error));
  if (reply.status != ARCMAS_OK) {
    L.error = valid_utf8(error);
    reason = reason_of(reply);  // the code the host passes on
  } else {
    std::string detail;
    L.answer = parse_answer(text, reason, detail);
    L.error = valid_utf8(detail);
  }

  // e) Lever A, or f) the fall-through to the rule proposal.
  double u = u_rule;
  int mode = s.mode;
  if (L.answer) {
    mode = L.answer->mode;
    poll_.answered(L.answer->mode);
    const int in_force = poll_.mode_in_force();
    if (hysteresis_ > 0.0 && in_force >= 0 && mode != in_force && !may_leave(in_force, s.v)) {
      // Lever C's hysteresis: the CV has not yet left the zone of the mode
      // in force by the margin, so that mode stays, with its own request
      // (ACTIVE at the rule's intensity, the answer's being for another mode).
      L.held = true;
      mode = in_force;
      u = law_.finish(lever_a(Answer{mode, sdk::band::intensity_percent(s.alpha), {}, {}}));
    } else if (L.answer->u_target) {
      u = law_.finish(*L.answer->u_target);  // Lever C's continuous target, Lever B's term added
    } else {
      u = law_.finish(lever_a(*L.answer));
    }
    L.u_answered = u;
  } else {
    const std::string name = kReasons[reason];
    L.fallback = true;
    L.fallback_reason = name;
    ++fallthroughs_;
    ++by_reason_[reason];
    // The reason, and the backend's or the parser's own words when they add to it.
    std::string why = name;
    if (!L.error.empty() && L.error != name)
      why = L.error.rfind(name + ":", 0) == 0 ? L.error : name + ": " + L.error;
    host_.warn(fmt::format(
        "{}: t = {} s: no usable answer from backend '{}' ({}); "
        "proposing the rule value {}",
        id_.name, obs.t_us / kMicrosPerSecond, backend_, why, mv_text(u_rule)));
  }

  // g) The guard of a safety override: the rule value (with the memory
  // term) whatever the answer said; the answer is still logged.
  // An answer gives its intensity in whole percent, so a faithful ACTIVE
  // answer lands up to half a step from the rule's exact alpha, and one
  // that rounds the other way (or truncates) a step at most. Within one
  // step, 1 % of the agent's span |u_saturate - u_idle|, the answer agrees
  // with the rule and is not counted as an override; the proposal is the
  // rule value all the same.
  rule::Request request{u, mode};
  if (rule::guard(safety_override_ && guard_, id_, host_, obs.t_us, {u_rule, s.mode}, request,
                  [this](double v) { return mv_text(v); })) {
    L.guard_applied = true;
    ++guard_overrides_;
  }
  L.u_request = request.u;
  last_ = std::move(L);
  return rule::send(law_, poll_, y, request);  // Lever B's next hold, the next poll's trend and mode in force
}

void LlmOperator::applied(SimTime, double u_applied) { law_.track(u_applied); }

nlohmann::json LlmOperator::record() const {
  const auto& L = last_;
  nlohmann::json r = rule::poll_record(L, L.fallback_reason ? L.fallback_reason->c_str() : nullptr);
  r["intensity"] = L.answer ? nlohmann::json(L.answer->intensity_pct) : nlohmann::json(nullptr);
  r["latency_s"] = L.latency_s;
  r["request_hash"] = L.request_hash ? nlohmann::json(*L.request_hash) : nlohmann::json(nullptr);
  r["attempts"] = L.attempts;
  r["flips"] = L.flips;
  r["oscillating"] = L.oscillating;
  if (lever_c()) {
    // The mode this poll proposed, in force until the next.
    r["mode_in_force"] = poll_.mode_in_force() < 0 ? nullptr : nlohmann::json(rule::mode_name(poll_.mode_in_force()));
    r["held"] = L.held;
    r["u_target"] = L.answer && L.answer->u_target ? nlohmann::json(*L.answer->u_target) : nlohmann::json(nullptr);
  }
  return r;
}

nlohmann::json LlmOperator::counters() const {
  nlohmann::json c = {{"llm_polls", llm_polls_},
                      {"fallthroughs", fallthroughs_},
                      {"guard_overrides", guard_overrides_}};
  // Every reason, zero included: the set of keys is the same in every run,
  // and the reasons add up to fallthroughs.
  for (std::size_t i = 0; i < kReasons.size(); ++i)
    c[std::string("fallthroughs_") + kReasons[i]] = by_reason_[i];
  return c;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::LlmOperator, "llm", "0.1.0", llm_param_schema)
