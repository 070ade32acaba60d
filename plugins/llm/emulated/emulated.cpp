#include "emulated.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "arcmas/toolkit/band_mode.hpp"
#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/canonical_json.hpp"
#include "arcmas/toolkit/dumped_json.hpp"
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

/** An operator answer, written as a model writes it: mode, intensity,
 *  rationale and, for Lever C, u_target, in that order. */
struct Answer {
  std::string mode;
  int intensity{0};
  std::string rationale;
  std::optional<double> u_target;

  /** The answer as JSON text, byte for byte what nlohmann::ordered_json's
   *  dump() writes for these members in this order. */
  std::string text() const {
    std::string out = "{\"mode\":";
    sdk::append_quoted_json(out, mode);
    out += ",\"intensity\":";
    out += std::to_string(intensity);
    out += ",\"rationale\":";
    sdk::append_quoted_json(out, rationale);
    if (u_target) {
      out += ",\"u_target\":";
      sdk::append_dumped_number(out, *u_target);
    }
    out += '}';
    return out;
  }
};

Answer answer(const std::string& mode, int intensity, const std::string& why) {
  return Answer{mode, intensity, std::string(kTag) + why, std::nullopt};
}

/** Lever C: u_target at @p fraction of the way from u_idle to u_saturate,
 *  when the request asks for one and gives both ends. */
void add_target(Answer& a, const EmulatedBackend::Reading& r, double fraction) {
  if (!r.continuous_target || !r.u_idle || !r.u_saturate) return;
  const double f = std::min(std::max(fraction, 0.0), 1.0);
  a.u_target = *r.u_idle + f * (*r.u_saturate - *r.u_idle);
}

/** The fault-free answer. */
Answer clean_answer(const EmulatedBackend::Reading& r) {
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
  return clean_answer(reading).text();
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
 *  member is scanned, not the prompt of several kilobytes beside it, and its
 *  text is the canonical one its hash is taken of; an operator's context is
 *  then read straight from its members' text (`reading`), without a tree.
 *  Any other request is parsed (`request`). */
struct Readable {
  std::optional<EmulatedBackend::Reading> reading;  // read from a canonical operator context
  nlohmann::json request;                           // otherwise: the request as parsed
  std::string context_hash;                         // empty: not known yet
};

/** What a number member read as: not a number, a finite double, or a
 *  number from_chars does not read to a finite double (out of range),
 *  which only the tree's parse can judge. */
struct NumberRead {
  bool number{false};
  std::optional<double> value;
};

/** @p value, the text of a JSON value from a canonical scan: as a double
 *  when it is a number, the double nlohmann::json's parse and get<double>()
 *  give (both round to nearest; the scan takes no integer "-0", which
 *  parses to +0 as an integer). */
NumberRead read_number(std::string_view value) {
  if (value.empty() || !(value.front() == '-' || (value.front() >= '0' && value.front() <= '9'))) return {};
  double v = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(v)) return {true, std::nullopt};
  return {true, v};
}

/** The values read_context() reads, straight from the members @p inner of
 *  a context object that a canonical scan took: a canonical string is one
 *  of the three modes only when its text is that mode in quotes (a
 *  canonical string escapes no letter), a boolean is the word. Nothing
 *  when a number is out of a double's range: the tree then decides. */
std::optional<EmulatedBackend::Reading> read_members(const std::vector<sdk::JsonMember>& inner) {
  EmulatedBackend::Reading r;
  bool readable = true;
  auto number = [&readable](std::string_view value) {
    const NumberRead n = read_number(value);
    if (n.number && !n.value) readable = false;
    return n.value;
  };
  for (const auto& c : inner) {
    if (c.key == "recommended_mode") {
      for (std::string_view quoted : {"\"IDLE\"", "\"ACTIVE\"", "\"SATURATED\""})
        if (c.value == quoted) r.mode = std::string(quoted.substr(1, quoted.size() - 2));
    } else if (c.key == "alpha") {
      r.alpha = number(c.value);
    } else if (c.key == "oscillating") {
      if (c.value == "true" || c.value == "false") r.oscillating = c.value == "true";
    } else if (c.key == "continuous_target") {
      r.continuous_target = c.value == "true";
    } else if (c.key == "u_idle") {
      r.u_idle = number(c.value);
    } else if (c.key == "u_saturate") {
      r.u_saturate = number(c.value);
    }
  }
  if (!readable) return std::nullopt;
  return r;
}

/** A request's context, @p text (its members @p inner when @p canonical),
 *  as the answer reads it: of an operator's only the members the answer
 *  reads (the mode, alpha and flag, and Lever C's target with the ends it
 *  lies between). A supervisor's or a monolith's ("kind") is parsed whole,
 *  as is one with a "timeout_s" of its own, which its hash leaves out. */
Readable readable_context(std::string_view text, const std::vector<sdk::JsonMember>& inner, bool canonical,
                          bool hash_context) {
  bool whole = !canonical || text.front() != '{';
  for (const auto& c : inner)
    if (c.key == "kind" || c.key == "timeout_s") whole = true;
  Readable r;
  if (!whole) {
    r.reading = read_members(inner);
    whole = !r.reading;
  }
  if (whole) {
    r.request = nlohmann::json{{"context", sdk::parse_bounded_json(text)}};
    const auto& c = r.request.at("context");
    if (hash_context && (!c.is_object() || !c.contains("timeout_s"))) r.context_hash = llm_request::sha256_hex(text);
  } else if (hash_context) {
    r.context_hash = llm_request::sha256_hex(text);
  }
  return r;
}

Readable readable_request(const std::string& request_json, bool hash_context) {
  // The host's request is canonical with its context first: only the
  // context is scanned, not the prompt of several kilobytes after it.
  constexpr std::string_view kHead = "{\"context\":{";
  std::vector<sdk::JsonMember> inner;
  if (std::string_view(request_json).starts_with(kHead)) {
    const std::string_view rest = std::string_view(request_json).substr(kHead.size() - 1);
    // The digits of a real are checked only where the context is hashed:
    // its values read the same whatever their form.
    if (const std::size_t n = hash_context ? sdk::canonical_json_prefix(rest, &inner)
                                           : sdk::canonical_json_prefix_any_reals(rest, &inner);
        n > 0)
      return readable_context(rest.substr(0, n), inner, true, hash_context);
  }
  std::vector<sdk::JsonMember> members;
  if (!request_json.empty() && request_json.front() == '{' && sdk::is_canonical_json(request_json, &members))
    for (const auto& m : members)
      if (m.key == "context") {
        const bool canonical = m.value.front() == '{' && sdk::is_canonical_json(m.value, &inner);
        return readable_context(m.value, inner, canonical, hash_context);
      }
  return Readable{std::nullopt, sdk::parse_bounded_json(request_json), {}};
}

}  // namespace

sdk::LlmBackend::Reply EmulatedBackend::complete(const std::string& request_json) {
  // With every fault rate zero no draw can pick a fault: the hash the draw
  // is taken of is then not computed (the portable SHA-256 of a context
  // costs more than the rest of the answer).
  const bool faults = timeout_ + malformed_ + schema_ + wrong_mode_ > 0;
  const Readable readable = readable_request(request_json, faults);
  const nlohmann::json& request = readable.request;
  // A supervisor's request is answered by its own rules (supervisor_answer.hpp),
  // a monolithic controller's by its own (monolith_answer.hpp); a context
  // read from its members has no "kind" and is an operator's.
  if (!readable.reading) {
    const bool supervisor = emulated::is_supervisor_request(request);
    if (supervisor || emulated::is_monolith_request(request)) {
      Reply r;
      r.attempts = 1;
      r.latency_s = latency_s_;
      if (auto text = supervisor ? emulated::supervisor_answer(request, r.error)
                                 : emulated::monolith_answer(request, r.error)) {
        r.ok = true;
        r.text = *text;
      } else {
        r.reason = sdk::llm::kTransport;  // no answer could be made: counted as no exchange
      }
      return r;
    }
  }
  // The fault draw, like the answer, comes from the request's context only:
  // neither the wording of a template nor the host's timeout_s moves it.
  const bool has_context = request.is_object() && request.contains("context");
  const std::string hash = !faults                         ? std::string()
                           : !readable.context_hash.empty() ? readable.context_hash
                                                            : llm_request::request_hash_of(has_context ? request.at("context") : request);
  const Reading reading = readable.reading ? *readable.reading : read_context(request);
  auto a = clean_answer(reading);

  Reply r;
  r.ok = true;
  r.attempts = 1;
  r.latency_s = latency_s_;
  switch (faults ? fault_for(hash) : Fault::none) {
    case Fault::none:
      r.text = a.text();
      break;
    case Fault::timeout:
      r.ok = false;
      r.error = "timeout: emulated fault";
      r.reason = sdk::llm::kTimeout;
      break;
    case Fault::malformed:
      // Cut off inside the mode string, as a truncated generation would be.
      r.text = "{\"mode\": \"" + a.mode.substr(0, 3);
      break;
    case Fault::schema:
      r.text = Answer{"HIGH", 3, std::string(kTag) + "fault injected: schema violation.", std::nullopt}.text();
      break;
    case Fault::wrong_mode: {
      const std::string rule = a.mode;
      a.mode = opposite_mode(rule);
      a.rationale = std::string(kTag) + "fault injected: wrong mode (the rule says " + rule + ").";
      r.text = a.text();
      break;
    }
  }
  return r;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::EmulatedBackend, "emulated", "0.1.0", emulated_param_schema)
