#include "emulated.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "arcmas/toolkit/band_mode.hpp"
#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/canonical_json.hpp"
#include "emulated_schema.hpp"
#include "arcmas/toolkit/request_hash.hpp"
#include "monolith_answer.hpp"
#include "supervisor_answer.hpp"

namespace arcmas::plugins {

namespace {

constexpr const char* kTag = "[emulated] ";

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

bool known_mode(const std::string& m) { return m == "IDLE" || m == "ACTIVE" || m == "SATURATED"; }

const char* sentence_for(const std::string& mode) {
  if (mode == "IDLE") return "CV below the band; stay idle.";
  if (mode == "SATURATED") return "CV above the band; push at full action.";
  return "CV inside the band; bind proportionally.";
}

std::string opposite_mode(const std::string& mode) {
  return mode == "SATURATED" ? "IDLE" : "SATURATED";  // IDLE and ACTIVE both flip to SATURATED
}

double rate(const sdk::Params& p, const std::string& key) {
  const double r = p.number(key, 0.0);
  if (!(r >= 0.0 && r <= 1.0))
    throw sdk::ParamError(p.path(key), "expected a rate between 0 and 1");
  return r;
}

nlohmann::ordered_json answer(const std::string& mode, int intensity, const std::string& why) {
  nlohmann::ordered_json a;
  a["mode"] = mode;
  a["intensity"] = intensity;
  a["rationale"] = std::string(kTag) + why;
  return a;
}

/** Lever C: u_target at @p fraction of the way from u_idle to u_saturate,
 *  when the request asks for one and gives both ends. */
void add_target(nlohmann::ordered_json& a, const EmulatedBackend::Reading& r, double fraction) {
  if (!r.continuous_target || !r.u_idle || !r.u_saturate) return;
  const double f = std::min(std::max(fraction, 0.0), 1.0);
  a["u_target"] = *r.u_idle + f * (*r.u_saturate - *r.u_idle);
}

/** The fault-free answer as a JSON object. */
nlohmann::ordered_json clean_answer(const EmulatedBackend::Reading& r) {
  if (r.oscillating && *r.oscillating) {
    auto a = answer("ACTIVE", 50, "oscillating; hold a moderate action.");
    add_target(a, r, 0.5);
    return a;
  }
  std::string missing;
  auto note = [&](const char* what) { missing += (missing.empty() ? "" : ", ") + std::string(what); };
  if (!r.mode) note("recommended mode");
  if (!r.alpha) note("linear alpha");
  if (!r.oscillating) note("oscillating flag");
  if (!missing.empty())
    return answer("IDLE", 0, "request lacks the " + missing + " in its context; answering IDLE.");
  // The answer's intensity is a whole percent: alpha rounded as the
  // operator rounds it for the prompt (alpha_pct), which is what a faithful
  // reader of that prompt answers.
  auto a = answer(*r.mode, sdk::band::intensity_percent(*r.alpha), sentence_for(*r.mode));
  add_target(a, r, *r.mode == "IDLE" ? 0.0 : *r.mode == "SATURATED" ? 1.0 : *r.alpha);
  return a;
}

}  // namespace

EmulatedBackend::EmulatedBackend(const sdk::Params& params, const sdk::Context& context,
                                 sdk::Host& host) {
  // Said once per run, where the user sees it: these are not a model's answers.
  host.warn("backend '" + context.name() +
            "' is the emulated stand-in: answers come from an offline rule-follower, not from a language model");
  seed_ = context.seed();
  timeout_ = rate(params, "fault_timeout");
  malformed_ = rate(params, "fault_malformed");
  schema_ = rate(params, "fault_schema");
  wrong_mode_ = rate(params, "fault_wrong_mode");
  if (timeout_ + malformed_ + schema_ + wrong_mode_ > 1.0 + 1e-12)
    throw sdk::ParamError(params.path("fault_wrong_mode"),
                          "the four fault rates add up to more than 1");
  latency_s_ = params.number("latency_s", 0.0);
  if (!(latency_s_ >= 0.0)) throw sdk::ParamError(params.path("latency_s"), "must be >= 0");
}

EmulatedBackend::Reading EmulatedBackend::read_context(const nlohmann::json& request) {
  Reading r;
  if (!request.is_object() || !request.contains("context") || !request.at("context").is_object()) return r;
  const auto& c = request.at("context");
  if (c.contains("recommended_mode") && c.at("recommended_mode").is_string()) {
    const std::string m = c.at("recommended_mode").get<std::string>();
    if (known_mode(m)) r.mode = m;
  }
  if (c.contains("alpha") && c.at("alpha").is_number()) {
    const double a = c.at("alpha").get<double>();
    if (std::isfinite(a)) r.alpha = a;
  }
  if (c.contains("oscillating") && c.at("oscillating").is_boolean()) r.oscillating = c.at("oscillating").get<bool>();
  r.continuous_target = c.contains("continuous_target") && c.at("continuous_target").is_boolean() &&
                        c.at("continuous_target").get<bool>();
  auto number = [&c](const char* key) -> std::optional<double> {
    if (c.contains(key) && c.at(key).is_number() && std::isfinite(c.at(key).get<double>())) return c.at(key).get<double>();
    return std::nullopt;
  };
  r.u_idle = number("u_idle");
  r.u_saturate = number("u_saturate");
  return r;
}

std::string EmulatedBackend::answer_text(const Reading& reading) {
  return clean_answer(reading).dump();
}

double EmulatedBackend::draw(const std::string& hash_hex) const {
  // The first 64 bits of the request's SHA-256, mixed with the run's seed.
  const std::uint64_t h = std::strtoull(hash_hex.substr(0, 16).c_str(), nullptr, 16);
  const std::uint64_t x = splitmix64(seed_ ^ splitmix64(h));
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

EmulatedBackend::Fault EmulatedBackend::fault_for(const std::string& hash_hex) const {
  const double u = draw(hash_hex);
  double edge = timeout_;
  if (u < edge) return Fault::timeout;
  if (u < (edge += malformed_)) return Fault::malformed;
  if (u < (edge += schema_)) return Fault::schema;
  if (u < (edge += wrong_mode_)) return Fault::wrong_mode;
  return Fault::none;
}

namespace {

/** The request as the answer reads it, and the hash of its context when
 *  that is known already. Every answer reads the request's context alone,
 *  so of a canonical request (the host sends one) with a context only that
 *  member is parsed, not the prompt of several kilobytes beside it, and its
 *  text is the canonical one its hash is taken of; any other request is
 *  parsed whole. */
struct Readable {
  nlohmann::json request;
  std::string context_hash;  // empty: not known yet
};

/** A request's context, @p text (its members @p inner when @p canonical),
 *  as the answer reads it: of an operator's only the members the answer
 *  reads are parsed (the mode, alpha and flag, and Lever C's target with
 *  the ends it lies between). A supervisor's or a monolith's ("kind") is
 *  parsed whole, as is one with a "timeout_s" of its own, which its hash
 *  leaves out. */
Readable readable_context(std::string_view text, const std::vector<sdk::JsonMember>& inner, bool canonical,
                          bool hash_context) {
  nlohmann::json context = nlohmann::json::object();
  bool whole = !canonical || text.front() != '{';
  for (const auto& c : inner) {
    if (c.key == "kind" || c.key == "timeout_s") whole = true;
    if (c.key == "alpha" || c.key == "oscillating" || c.key == "recommended_mode" ||
        c.key == "continuous_target" || c.key == "u_idle" || c.key == "u_saturate")
      context[std::string(c.key)] = sdk::parse_bounded_json(c.value);
  }
  if (whole) context = sdk::parse_bounded_json(text);
  Readable r{nlohmann::json{{"context", std::move(context)}}, {}};
  const auto& c = r.request.at("context");
  if (hash_context && (!c.is_object() || !c.contains("timeout_s"))) r.context_hash = llm_request::sha256_hex(text);
  return r;
}

Readable readable_request(const std::string& request_json, bool hash_context) {
  // The host's request is canonical with its context first: only the
  // context is scanned, not the prompt of several kilobytes after it.
  constexpr std::string_view kHead = "{\"context\":{";
  std::vector<sdk::JsonMember> inner;
  if (std::string_view(request_json).starts_with(kHead)) {
    const std::string_view rest = std::string_view(request_json).substr(kHead.size() - 1);
    if (const std::size_t n = sdk::canonical_json_prefix(rest, &inner); n > 0)
      return readable_context(rest.substr(0, n), inner, true, hash_context);
  }
  std::vector<sdk::JsonMember> members;
  if (!request_json.empty() && request_json.front() == '{' && sdk::is_canonical_json(request_json, &members))
    for (const auto& m : members)
      if (m.key == "context") {
        const bool canonical = m.value.front() == '{' && sdk::is_canonical_json(m.value, &inner);
        return readable_context(m.value, inner, canonical, hash_context);
      }
  return Readable{sdk::parse_bounded_json(request_json), {}};
}

}  // namespace

sdk::LlmBackend::Reply EmulatedBackend::complete(const std::string& request_json) {
  // With every fault rate zero no draw can pick a fault: the hash the draw
  // is taken of is then not computed (the portable SHA-256 of a context
  // costs more than the rest of the answer).
  const bool faults = timeout_ + malformed_ + schema_ + wrong_mode_ > 0;
  const Readable readable = readable_request(request_json, faults);
  const nlohmann::json& request = readable.request;
  // A supervisor's request is answered by its own rules (supervisor_answer.hpp).
  if (emulated::is_supervisor_request(request)) {
    Reply r;
    r.attempts = 1;
    r.latency_s = latency_s_;
    if (auto text = emulated::supervisor_answer(request, r.error)) {
      r.ok = true;
      r.text = *text;
    } else {
      r.reason = sdk::llm::kTransport;  // no answer could be made: counted as no exchange
    }
    return r;
  }
  // So is a monolithic controller's (monolith_answer.hpp).
  if (emulated::is_monolith_request(request)) {
    Reply r;
    r.attempts = 1;
    r.latency_s = latency_s_;
    if (auto text = emulated::monolith_answer(request, r.error)) {
      r.ok = true;
      r.text = *text;
    } else {
      r.reason = sdk::llm::kTransport;  // no answer could be made: counted as no exchange
    }
    return r;
  }
  // The fault draw, like the answer, comes from the request's context only:
  // neither the wording of a template nor the host's timeout_s moves it.
  const bool has_context = request.is_object() && request.contains("context");
  const std::string hash = !faults                         ? std::string()
                           : !readable.context_hash.empty() ? readable.context_hash
                                                            : llm_request::request_hash_of(has_context ? request.at("context") : request);
  const Reading reading = read_context(request);
  auto a = clean_answer(reading);

  Reply r;
  r.ok = true;
  r.attempts = 1;
  r.latency_s = latency_s_;
  switch (faults ? fault_for(hash) : Fault::none) {
    case Fault::none:
      r.text = a.dump();
      break;
    case Fault::timeout:
      r.ok = false;
      r.error = "timeout: emulated fault";
      r.reason = sdk::llm::kTimeout;
      break;
    case Fault::malformed:
      // Cut off inside the mode string, as a truncated generation would be.
      r.text = "{\"mode\": \"" + a["mode"].get<std::string>().substr(0, 3);
      break;
    case Fault::schema: {
      nlohmann::ordered_json bad;
      bad["mode"] = "HIGH";
      bad["intensity"] = 3;
      bad["rationale"] = std::string(kTag) + "fault injected: schema violation.";
      r.text = bad.dump();
      break;
    }
    case Fault::wrong_mode: {
      const std::string rule = a["mode"].get<std::string>();
      a["mode"] = opposite_mode(rule);
      a["rationale"] = std::string(kTag) + "fault injected: wrong mode (the rule says " + rule + ").";
      r.text = a.dump();
      break;
    }
  }
  return r;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::EmulatedBackend, "emulated", "0.1.0", emulated_param_schema)
