#include <catch2/catch.hpp>

#include <cmath>
#include <deque>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "llm.hpp"

using arcmas::plugins::LlmOperator;
using nlohmann::json;
namespace sdk = arcmas::sdk;
namespace rule = arcmas::plugins::rule;

namespace {

/* ---- a host whose LLM answers from a script ----------------------------- */

struct Scripted {
  int32_t status{ARCMAS_OK};
  std::string text;
  std::string error;
  double latency_s{0.25};
};

Scripted ok(const std::string& text) { return {ARCMAS_OK, text, "", 0.25}; }
Scripted answer(const std::string& mode, int intensity, const std::string& why = "test") {
  return ok(json{{"mode", mode}, {"intensity", intensity}, {"rationale", why}}.dump());
}
Scripted failure(const std::string& error, int32_t status = ARCMAS_ERROR) {
  return {status, "", error, 0.0};
}

struct FakeHost {
  std::deque<Scripted> script;
  Scripted otherwise = answer("ACTIVE", 50, "default");
  std::vector<std::string> requests;
  std::vector<std::string> backends;
  std::vector<std::pair<int, std::string>> logs;
  // The strings of the last reply, alive until the next call.
  std::string text, error, hash;
  arcmas_host raw{};

  FakeHost() {
    raw.struct_size = sizeof(arcmas_host);
    raw.ctx = this;
    raw.log = [](void* ctx, int32_t level, const char* message) {
      static_cast<FakeHost*>(ctx)->logs.emplace_back(level, message);
    };
    raw.param_error = nullptr;
    raw.call_llm = [](void* ctx, const char* backend, const char* request,
                      arcmas_llm_reply* reply) -> int32_t {
      auto& self = *static_cast<FakeHost*>(ctx);
      self.backends.emplace_back(backend);
      self.requests.emplace_back(request);
      Scripted s = self.otherwise;
      if (!self.script.empty()) {
        s = self.script.front();
        self.script.pop_front();
      }
      self.text = s.text;
      self.error = s.error;
      self.hash = "hash-" + std::to_string(self.requests.size());
      reply->status = s.status;
      reply->text = self.text.c_str();
      reply->error = self.error.c_str();
      reply->latency_s = s.latency_s;
      reply->attempts = 1;
      reply->request_hash = self.hash.c_str();
      return s.status;
    };
  }
  json last_request() const { return json::parse(requests.back()); }
  std::string last_state() const { return last_request()["messages"][3]["content"]; }
  std::size_t warnings() const {
    std::size_t n = 0;
    for (const auto& l : logs) n += l.first == ARCMAS_LOG_WARN;
    return n;
  }
};

/* ---- the scenario's templates, as the host passes them ----------------- */

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string prompt_path(const std::string& file) { return std::string(ARCMAS_TEST_PROMPTS_DIR) + "/" + file; }

/** The "prompts" entry of a create() context: the shipped templates, and
 *  @p extra ones ({name: text}). */
json prompts_context(const json& extra = json::object()) {
  json out = json::object();
  for (const char* n : {"operator_system", "operator_identity", "operator_state"})
    out[n] = {{"file", prompt_path(std::string(n) + ".txt")}, {"text", read_text(prompt_path(std::string(n) + ".txt"))}};
  for (const auto& [name, text] : extra.items()) out[name] = {{"file", name + ".txt"}, {"text", text}};
  return out;
}

/** A shipped template's text as it renders when it has no placeholders:
 *  without the file's final newline. */
std::string template_text(const std::string& name) {
  std::string t = read_text(prompt_path(name + ".txt"));
  if (!t.empty() && t.back() == '\n') t.pop_back();
  return t;
}

const json kPrompts = {{"system", "operator_system"}, {"identity", "operator_identity"}, {"state", "operator_state"}};

// Signal order: C, T, sp_tc_5, sp_cc_1000, sp_tc_0, u0
sdk::Context context(const std::string& name, double period_s, double initial_u,
                     const json& extra_prompts = json::object()) {
  json signal_info = json::object();
  for (const char* s : {"C", "T", "sp_tc_5", "sp_cc_1000", "sp_tc_0", "u0"})
    signal_info[s] = {{"unit", ""}, {"format", ".4g"}};
  return sdk::Context(json{{"name", name},
                           {"mv", "u1"},
                           {"signals", {"C", "T", "sp_tc_5", "sp_cc_1000", "sp_tc_0", "u0"}},
                           {"signal_info", signal_info},
                           {"mv_info", {{"u1", {{"unit", "%"}, {"format", ".2f"}, {"min", 0.0}, {"max", 100.0}}}}},
                           {"period_s", period_s},
                           {"sample_period_s", 2.0},
                           {"initial_u", initial_u},
                           {"seed", 1},
                           {"prompts", prompts_context(extra_prompts)}});
}

LlmOperator make(FakeHost& fake, const json& params, const std::string& name = "tc_5",
                 double period_s = 60.0, double initial_u = 50.0,
                 const json& extra_prompts = json::object()) {
  sdk::Host host(&fake.raw);
  return LlmOperator(sdk::Params(params), context(name, period_s, initial_u, extra_prompts), host);
}

std::string error_key(const json& params, const json& extra_prompts = json::object()) {
  FakeHost fake;
  try {
    make(fake, params, "tc_5", 60.0, 50.0, extra_prompts);
  } catch (const sdk::ParamError& e) {
    return e.key();
  }
  return "<no error>";
}

std::string error_message(const json& params, const json& extra_prompts = json::object()) {
  FakeHost fake;
  try {
    make(fake, params, "tc_5", 60.0, 50.0, extra_prompts);
  } catch (const sdk::ParamError& e) {
    return e.what();
  }
  return "<no error>";
}

// tc_5: T >= 5, fan, MIN stage. cc_1000: C <= 1000, fan, MAX stage.
json tc5(bool lever_b = false, double rate_max = 1e6) {
  json p = {{"cv", "T"}, {"sp", 5.0}, {"constraint", "lower"}, {"u_idle", 100.0}, {"u_saturate", 0.0}, {"pb", 2.0}, {"rate_max", rate_max}, {"lever_b", lever_b}, {"unit", "degC"}, {"mv_label", "fan u1"}, {"prompts", kPrompts}};
  if (lever_b) p["Ti"] = 100;
  return p;
}
json cc1000(bool lever_b = false, double rate_max = 1e6) {
  json p = {{"cv", "C"}, {"sp", "sp_cc_1000"}, {"constraint", "upper"}, {"u_idle", 0.0}, {"u_saturate", 100.0}, {"pb", 100.0}, {"rate_max", rate_max}, {"lever_b", lever_b}, {"unit", "ppm"}, {"mv_label", "fan u1"}, {"prompts", kPrompts}};
  if (lever_b) p["Ti"] = "10 min";
  return p;
}
json tc0(bool guard = true) {
  return {{"cv", "T"}, {"sp", "sp_tc_0"}, {"constraint", "lower"}, {"u_idle", 100.0}, {"u_saturate", 0.0}, {"pb", 2.0}, {"rate_max", 1e6}, {"lever_b", false}, {"unit", "degC"}, {"safety_override", true}, {"guard", guard}, {"prompts", kPrompts}};
}

struct Poll {
  double u;
  std::string mode;
  json rec;
};

Poll poll(LlmOperator& op, double t_s, double C, double T) {
  std::vector<double> s{C, T, 5.0, 1000.0, 0.0, 50.0};
  auto p = op.propose(
      sdk::Observation{static_cast<arcmas::SimTime>(std::llround(t_s * 1e6)), s.data(), s.size()});
  REQUIRE(p.mode_name != nullptr);
  CHECK(rule::mode_code(p.mode_name) == p.mode);
  return {p.u, p.mode_name, op.record()};
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

bool has_line(const std::string& text, const std::string& line) {
  for (const auto& l : lines(text))
    if (l == line) return true;
  return false;
}

/** How many lines match @p pattern in full. */
int count_matching(const std::string& text, const std::string& pattern) {
  const std::regex re(pattern);
  int n = 0;
  for (const auto& l : lines(text)) n += std::regex_match(l, re);
  return n;
}

}  // namespace

TEST_CASE("llm: Lever A on a MAX agent (cc_1000)") {
  FakeHost fake;
  auto op = make(fake, cc1000(), "cc_1000");
  // C = 1000: v = 0, ACTIVE, alpha 0.5; the rule alone would propose 50.
  fake.script = {answer("IDLE", 90), answer("SATURATED", 0, "CO2 is fine, keep the fan low"),
                 answer("ACTIVE", 25), ok(R"({"mode":"ACTIVE","intensity":100.0,"rationale":"max"})")};
  auto p = poll(op, 60, 1000.0, 10.0);
  CHECK(p.u == 0.0);
  CHECK(p.mode == "IDLE");
  CHECK(p.rec["mode"] == "IDLE");
  CHECK(p.rec["recommended_mode"] == "ACTIVE");
  CHECK(p.rec["fallback"] == false);
  CHECK(p.rec["fallback_reason"].is_null());
  // SATURATED means u_saturate, whatever the rationale says.
  p = poll(op, 120, 1000.0, 10.0);
  CHECK(p.u == 100.0);
  CHECK(p.mode == "SATURATED");
  CHECK(p.rec["rationale"] == "CO2 is fine, keep the fan low");
  p = poll(op, 180, 1000.0, 10.0);
  CHECK(p.u == 25.0);
  CHECK(p.rec["intensity"] == 25);
  CHECK(p.rec["u_request"] == 25.0);
  p = poll(op, 240, 1000.0, 10.0);  // an integral number with a fraction is a whole percent
  CHECK(p.u == 100.0);
  CHECK(p.rec["latency_s"] == 0.25);
  CHECK(p.rec["request_hash"] == "hash-4");
  CHECK(p.rec["intensity"] == 100);
  CHECK(op.counters() == json{{"llm_polls", 4},
                              {"fallthroughs", 0},
                              {"guard_overrides", 0},
                              {"fallthroughs_transport", 0},
                              {"fallthroughs_timeout", 0},
                              {"fallthroughs_http_status", 0},
                              {"fallthroughs_malformed_json", 0},
                              {"fallthroughs_schema", 0},
                              {"fallthroughs_out_of_range", 0},
                              {"fallthroughs_too_large", 0}});
}

TEST_CASE("llm: Lever A on a MIN agent (tc_5), a fenced answer, and the Lever-B term") {
  FakeHost fake;
  auto op = make(fake, tc5());
  fake.script = {answer("SATURATED", 10), answer("IDLE", 10), answer("ACTIVE", 25),
                 ok("  ```json\n{\"mode\": \"ACTIVE\", \"intensity\": 50, \"rationale\": \"x\"}\n```\n")};
  CHECK(poll(op, 60, 0, 5.0).u == 0.0);  // SATURATED on a MIN agent: 0
  CHECK(poll(op, 120, 0, 5.0).u == 100.0);
  CHECK(poll(op, 180, 0, 5.0).u == 75.0);
  auto p = poll(op, 240, 0, 5.0);
  CHECK(p.rec["fallback"] == false);
  CHECK(p.u == 50.0);

  // Lever B: dt = 10 s, Ti = 100 s, K_i = -0.5; T = 4.5: v = 0.5, e_int = 5,
  // u_extra = -2.5, so ACTIVE 0.5 gives 50 - 2.5.
  FakeHost fb;
  auto withb = make(fb, tc5(true), "tc_5", 10.0);
  fb.script = {answer("ACTIVE", 50)};
  p = poll(withb, 10, 0, 4.5);
  CHECK(p.rec["e_int"] == 5.0);
  CHECK(p.rec["u_extra"] == -2.5);
  CHECK(p.u == 47.5);
}

TEST_CASE("llm: every kind of failure falls through to the rule proposal and is counted") {
  FakeHost fake;
  // Lever B on and a 10 %/min slew at a 60 s poll: the fall-through value
  // must carry both, exactly as the rule law computes them.
  auto op = make(fake, tc5(true, 10.0));
  rule::Law ref(op.identity().law, 50.0);
  fake.script = {ok("{mode: ACTIVE"),
                 ok(R"({"mode":"HIGH","intensity":3,"rationale":"x"})"),
                 ok(R"({"mode":"ACTIVE","intensity":50,"rationale":"x","u":30})"),
                 ok(R"({"mode":"ACTIVE","rationale":"no intensity"})"),
                 ok("[1, 2]"),
                 failure("connection refused by 127.0.0.1:8080"),
                 failure("timeout: no answer within 30 s (read_timeout_s)"),
                 ok(""),
                 ok(R"({"mode":"ACTIVE","intensity":0.5,"rationale":"a fraction, as the paper wrote it"})"),
                 ok(R"({"mode":"ACTIVE","intensity":101,"rationale":"x"})"),
                 ok(R"({"mode":"ACTIVE","intensity":-1,"rationale":"x"})"),
                 ok(R"({"mode":"ACTIVE","intensity":123E1231231231231231,"rationale":"x"})"),
                 failure("http_status: HTTP 404 from http://127.0.0.1:8080/v1/chat/completions: no such model"),
                 failure("HTTP 503 from a backend that names no reason"),
                 failure("too_large: the answer exceeds max_response_bytes"),
                 failure("transport: connection to http://127.0.0.1:8080 dropped"),
                 failure("malformed_json: unexpected response (no choices[0].message.content): {}"),
                 failure("")};
  const std::vector<std::string> reasons = {
      "malformed_json", "schema", "schema", "schema", "schema", "transport",
      "timeout", "malformed_json", "schema", "out_of_range", "out_of_range", "out_of_range",
      "http_status", "http_status", "too_large", "transport", "malformed_json", "transport"};
  REQUIRE(reasons.size() == fake.script.size());
  const std::vector<double> T = {4.5, 4.0, 3.0, 5.5, 6.5, 4.8, 4.2, 5.0, 4.6,
                                 4.4, 5.2, 4.9, 4.1, 3.9, 5.1, 4.7, 4.3, 5.3};
  for (std::size_t i = 0; i < reasons.size(); ++i) {
    INFO("poll " << i);
    ref.poll(T[i], 5.0);
    const double expected = ref.rule_proposal();
    auto p = poll(op, 60.0 * static_cast<double>(i + 1), 0, T[i]);
    CHECK(p.u == expected);
    CHECK(p.mode == std::string(rule::mode_name(ref.last().mode)));
    CHECK(p.rec["fallback"] == true);
    CHECK(p.rec["fallback_reason"] == reasons[i]);
    CHECK(p.rec["mode"].is_null());
    CHECK(p.rec["u_extra"] == ref.last().u_extra);
    // What was wrong, in words (the last backend gave none).
    if (i + 1 < reasons.size()) CHECK_FALSE(p.rec.value("error", std::string{}).empty());
    if (i == 0) CHECK(p.u == 10.0);  // 25 - 15 = 10 wanted: the first request is not slewed
    op.applied(0, p.u);
    ref.note_sent(p.u);
  }
  // Each reason under its own name; together they are the fall-throughs.
  CHECK(op.counters() == json{{"llm_polls", 18},
                              {"fallthroughs", 18},
                              {"guard_overrides", 0},
                              {"fallthroughs_transport", 3},
                              {"fallthroughs_timeout", 1},
                              {"fallthroughs_http_status", 2},
                              {"fallthroughs_malformed_json", 3},
                              {"fallthroughs_schema", 5},
                              {"fallthroughs_out_of_range", 3},
                              {"fallthroughs_too_large", 1}});
  CHECK(fake.warnings() == 18);  // never silent
  for (std::size_t i = 0; i < fake.logs.size(); ++i) UNSCOPED_INFO(fake.logs[i].second);
  CHECK(fake.logs[1].second.find("schema") != std::string::npos);
  CHECK(fake.logs[6].second.find("(timeout: no answer within 30 s") != std::string::npos);
  // A fatal backend failure stops the run.
  fake.script = {failure("replay cassette has no answer for this request", ARCMAS_FATAL)};
  CHECK_THROWS_AS(poll(op, 600, 0, 5.0), std::runtime_error);
}

TEST_CASE("llm: the guard of a safety override (tc_0)") {
  FakeHost fake;
  auto op = make(fake, tc0(true), "tc_0");
  // T = -1.5: v = 1.5, SATURATED: the rule proposes 0 (fan to minimum).
  fake.script = {answer("IDLE", 0, "barn looks fine"), answer("SATURATED", 100, "freezing"),
                 failure("connection reset")};
  auto p = poll(op, 60, 0, -1.5);
  CHECK(p.u == 0.0);
  CHECK(p.mode == "SATURATED");
  CHECK(p.rec["guard_applied"] == true);
  CHECK(p.rec["mode"] == "IDLE");  // the answer is still logged
  CHECK(p.rec["rationale"] == "barn looks fine");
  CHECK(p.rec["u_answered"].get<double>() > p.u + 1.0);  // and what it asked for
  CHECK(p.rec["u_request"] == p.u);
  CHECK(op.counters()["guard_overrides"] == 1);
  p = poll(op, 120, 0, -1.5);  // the answer agrees with the rule: nothing to override
  CHECK(p.u == 0.0);
  CHECK(p.rec["guard_applied"] == false);
  CHECK(p.rec["u_answered"] == 0.0);
  p = poll(op, 180, 0, -1.5);  // a fall-through is the rule value anyway
  CHECK(p.rec["fallback"] == true);
  CHECK(p.rec["u_answered"].is_null());
  CHECK(p.rec["guard_applied"] == false);
  CHECK(op.counters()["llm_polls"] == 3);
  CHECK(op.counters()["fallthroughs"] == 1);
  CHECK(op.counters()["fallthroughs_transport"] == 1);
  CHECK(op.counters()["guard_overrides"] == 1);

  // T = -0.234: v = 0.234, ACTIVE, alpha 0.617, the rule proposes 38.3 %.
  // The whole-percent answers 62 (the faithful one) and 61 are within one
  // step of the span (1 %) and agree with the rule; 60 does not.
  fake.script = {answer("ACTIVE", 62), answer("ACTIVE", 61), answer("ACTIVE", 60)};
  double t = 180;
  double asked = 38.0;  // 100 + 0.62 (0 - 100), then 39 and 40
  for (const bool overridden : {false, false, true}) {
    p = poll(op, t += 60, 0, -0.234);
    CHECK(p.rec["recommended_mode"] == "ACTIVE");
    CHECK(p.u == Approx(38.3).margin(1e-9));
    CHECK(p.rec["u_answered"].get<double>() == Approx(asked).margin(1e-9));
    asked += 1.0;
    CHECK(p.rec["guard_applied"] == overridden);
  }
  CHECK(op.counters()["guard_overrides"] == 2);

  FakeHost open;
  auto unguarded = make(open, tc0(false), "tc_0");
  open.script = {answer("IDLE", 0, "barn looks fine")};
  p = poll(unguarded, 60, 0, -1.5);
  CHECK(p.u == 100.0);
  CHECK(p.mode == "IDLE");
  CHECK(p.rec["guard_applied"] == false);
  CHECK(unguarded.counters()["guard_overrides"] == 0);
}

TEST_CASE("llm: Lever D flags oscillation from the recommended modes") {
  // cc_1000, PB = 100: C = 900 is IDLE, C = 1000 is ACTIVE.
  SECTION("5 flips in 12 polls") {
    FakeHost fake;
    auto op = make(fake, cc1000(), "cc_1000");
    const std::vector<double> C = {900, 1000, 900, 1000, 900, 1000,
                                   1000, 1000, 1000, 1000, 1000, 1000};
    for (std::size_t i = 0; i < C.size(); ++i) poll(op, 60.0 * (i + 1), C[i], 10.0);
    const std::string state = fake.last_state();
    CHECK(has_line(state, "RECENT HISTORY  (last 12 polls)"));
    CHECK(has_line(state, "  recommended modes : IAIAIAAAAAAA"));
    CHECK(has_line(state, "  answered modes    : AAAAAAAAAAA?"));
    CHECK(has_line(state, "  peak-to-peak: 100.000 ppm     mode flips: 5"));
    CHECK(has_line(state, "  oscillating: true"));
    CHECK_FALSE(has_line(state, "  oscillating: false"));
    CHECK(op.record()["oscillating"] == true);
    // One poll later the first flip has left the window: 4 flips.
    poll(op, 780, 1000, 10.0);
    CHECK(has_line(fake.last_state(), "  oscillating: false"));
    CHECK(has_line(fake.last_state(), "  peak-to-peak: 100.000 ppm     mode flips: 4"));
  }
  SECTION("4 flips in 12 polls") {
    FakeHost fake;
    auto op = make(fake, cc1000(), "cc_1000");
    const std::vector<double> C = {900, 1000, 900, 1000, 900, 900,
                                   900, 900, 900, 900, 900, 900};
    for (std::size_t i = 0; i < C.size(); ++i) poll(op, 60.0 * (i + 1), C[i], 10.0);
    CHECK(has_line(fake.last_state(), "  oscillating: false"));
    CHECK(has_line(fake.last_state(), "  recommended modes : IAIAIIIIIIII"));
  }
  SECTION("the answers do not count") {
    FakeHost fake;
    auto op = make(fake, cc1000(), "cc_1000");
    for (int i = 0; i < 12; ++i) {
      fake.script.push_back(answer(i % 2 ? "SATURATED" : "IDLE", 0));
      poll(op, 60.0 * (i + 1), 1000.0, 10.0);
    }
    CHECK(has_line(fake.last_state(), "  answered modes    : ISISISISISI?"));
    CHECK(has_line(fake.last_state(), "  oscillating: false"));
  }
}

TEST_CASE("llm: the STATE message carries each machine-readable line") {
  FakeHost fake;
  json params = tc5(true, 10.0);
  params["Ti"] = "30 min";
  auto op = make(fake, params);
  // t = 540 s: T = 4.75, v = 0.25, alpha 0.625; e_int = 15.
  fake.script = {answer("ACTIVE", 60)};
  auto p = poll(op, 540, 0, 4.75);
  CHECK(p.u == Approx(40.0 - 15.0 / 36.0));  // the first request is not slewed
  std::string state = fake.last_state();
  CHECK(has_line(state, "  v           = +0.250 degC (positive = unsafe side), trend = +0.000 degC/min"));
  CHECK(has_line(state, "  binding duration  : 0 s continuous on the unsafe side"));
  op.applied(0, 40.0);
  // t = 600 s: T = 4.5: v = 0.5, alpha 0.75, trend -0.25 degC/min;
  // e_int = 15 + 30 = 45, u_extra = -45/36 = -1.25.
  p = poll(op, 600, 0, 4.5);
  state = fake.last_state();
  for (const char* line :
       {"CURRENT STATE  (t = 600 s)",
        "  measurement = 4.50 degC",
        "  setpoint    = 5.00 degC",
        "  v           = +0.500 degC (positive = unsafe side), trend = -0.250 degC/min",
        "  zone        : |v| = 0.500 vs PB/2 = 1.000, inside band (linear alpha = 0.7500, intensity 75)",
        "  recommended mode (from rule)  : ACTIVE",
        "  previous u_request  = 39.58 %",
        "MEMORY",
        "  binding duration  : 60 s continuous on the unsafe side",
        "  integrated drift  : e_int = 45.000 degC*s",
        "  u_extra applied  : -1.25 %  (already added; Ti = 1800 s)",
        "RECENT HISTORY  (last 2 polls)",
        "  recommended modes : AA",
        "  answered modes    : A?",
        "  measurements      : 4.75 4.5",  // in the CV's format (".4g" here)
        "  peak-to-peak: 0.250 degC     mode flips: 0",
        "  oscillating: false"}) {
    INFO(line);
    CHECK(has_line(state, line));
  }
  // The same lines by pattern, each exactly once.
  const std::string num = R"([-+]?[0-9]+\.)";
  for (const std::string& re : std::vector<std::string>{
           std::string(R"(CURRENT STATE  \(t = [0-9]+ s\))"),
           "  measurement = " + num + "[0-9]{2} degC",
           "  setpoint    = " + num + "[0-9]{2} degC",
           "  v           = [-+][0-9]+\\.[0-9]{3} degC \\(positive = unsafe side\\), trend = "
           "[-+][0-9]+\\.[0-9]{3} degC/min",
           "  zone        : \\|v\\| = [0-9]+\\.[0-9]{3} vs PB/2 = [0-9]+\\.[0-9]{3}, "
           "(below band|inside band|above band) \\(linear alpha = [0-9]\\.[0-9]{4}, intensity [0-9]{1,3}\\)",
           std::string("  recommended mode \\(from rule\\)  : (IDLE|ACTIVE|SATURATED)"),
           "  previous u_request  = " + num + "[0-9]{2} %",
           std::string("MEMORY"),
           "  u_extra applied  : [-+][0-9]+\\.[0-9]{2} %  \\(already added; Ti = [0-9.]+ s\\)",
           std::string(R"(RECENT HISTORY  \(last [0-9]+ polls\))"),
           "  peak-to-peak: [0-9]+\\.[0-9]{3} degC     mode flips: [0-9]+",
           std::string("  oscillating: (true|false)")}) {
    INFO(re);
    CHECK(count_matching(state, re) == 1);
  }
  CHECK(lines(state).back().find("one JSON object") != std::string::npos);
  CHECK(lines(state).back().find("recommends ACTIVE") != std::string::npos);
  // The two other zones.
  op.applied(0, 40.0);
  poll(op, 660, 0, 7.0);
  CHECK(count_matching(fake.last_state(), ".*, below band \\(linear alpha = 0\\.0000, intensity 0\\)") == 1);
  CHECK(has_line(fake.last_state(), "  recommended mode (from rule)  : IDLE"));
  CHECK(has_line(fake.last_state(), "  binding duration  : 0 s continuous on the unsafe side"));
  poll(op, 720, 0, 2.5);
  CHECK(count_matching(fake.last_state(), ".*, above band \\(linear alpha = 1\\.0000, intensity 100\\)") == 1);
  CHECK(has_line(fake.last_state(), "  recommended mode (from rule)  : SATURATED"));
}

TEST_CASE("llm: the request, and a SYSTEM message byte-identical for two agents") {
  FakeHost fake;
  auto a = make(fake, tc5());
  json b_params = cc1000();
  b_params["backend"] = "fast";
  b_params["max_tokens"] = 64;
  auto b = make(fake, b_params, "cc_1000");
  poll(a, 60, 900, 6.0);
  const json ra = fake.last_request();
  poll(b, 60, 1100, 6.0);
  const json rb = fake.last_request();
  CHECK(fake.backends == std::vector<std::string>{"operator", "fast"});

  for (const json* r : {&ra, &rb}) {
    REQUIRE((*r)["messages"].size() == 4);
    CHECK((*r)["messages"][0]["role"] == "system");
    CHECK((*r)["messages"][1]["role"] == "user");
    CHECK((*r)["messages"][2] == json{{"role", "assistant"}, {"content", "Understood."}});
    CHECK((*r)["messages"][3]["role"] == "user");
    CHECK((*r)["schema"] == LlmOperator::answer_schema(false));  // no Lever C: no u_target offered
    CHECK((*r)["schema_name"] == "operator_output");
  }
  CHECK(ra["max_tokens"] == 200);
  CHECK(rb["max_tokens"] == 64);
  const std::string sa = ra["messages"][0]["content"], sb = rb["messages"][0]["content"];
  CHECK(sa == sb);
  CHECK(sa == template_text("operator_system"));
  for (const char* id : {"tc_5", "cc_1000", "sp_", "fan u1"}) CHECK(sa.find(id) == std::string::npos);
  for (const char* topic : {"IDLE (v < -PB/2)", "SATURATED (v > PB/2)", "MEMORY", "RECENT HISTORY",
                            "oscillating: true", "about 50", "whole number from 0 to 100", "u_idle", "u_saturate",
                            "\"rationale\"", "80 characters", "orchestrator"})
    CHECK(sa.find(topic) != std::string::npos);

  const std::string ia = ra["messages"][1]["content"], ib = rb["messages"][1]["content"];
  CHECK(ia.find("tc_5") != std::string::npos);
  CHECK(ia.find("T >= 5 degC") != std::string::npos);
  CHECK(ia.find("push MV DOWN when violated") != std::string::npos);
  CHECK(ia.find("fan u1") != std::string::npos);
  CHECK(ib.find("C <= 1000 ppm") != std::string::npos);
  CHECK(ib.find("push MV UP when violated") != std::string::npos);

  // The answer schema as the plugin embeds it.
  const json& s = LlmOperator::output_schema();
  CHECK(s["additionalProperties"] == false);
  CHECK(s["required"] == json{"mode", "intensity", "rationale"});
  CHECK(s["properties"]["mode"]["enum"] == json{"IDLE", "ACTIVE", "SATURATED"});
  // Only constraints a grammar-constrained server enforces: integer bounds.
  CHECK(s["properties"]["intensity"]["type"] == "integer");
  CHECK(s["properties"]["intensity"]["minimum"] == 0);
  CHECK(s["properties"]["intensity"]["maximum"] == 100);
  CHECK(s["properties"]["rationale"]["maxLength"] == 200);
  // Lever C's optional target, offered only to an agent that reads it.
  CHECK(s["properties"]["u_target"]["type"] == "number");
  CHECK(LlmOperator::answer_schema(true) == s);
  json without = s;
  without["properties"].erase("u_target");
  CHECK(LlmOperator::answer_schema(false) == without);
}

TEST_CASE("llm: u stays in [0, 100] and within the slew limit over random replies") {
  std::mt19937_64 rng(20240601);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const bool min_agent : {true, false}) {
    FakeHost fake;
    json params = min_agent ? tc5(true, 10.0) : cc1000(true, 10.0);
    auto op = make(fake, params, min_agent ? "tc_5" : "cc_1000");
    rule::Law ref(op.identity().law, 50.0);
    const double step = 10.0 * 60.0 / 60.0;
    double sent = 0.0;  // the agent's own last proposal
    std::uint64_t bad = 0;
    for (int i = 0; i < 3000; ++i) {
      const double r = unit(rng);
      const char* modes[] = {"IDLE", "ACTIVE", "SATURATED"};
      bool valid = false;
      int mode = 0;
      int intensity = 0;
      if (r < 0.6) {
        mode = static_cast<int>(unit(rng) * 3) % 3;
        intensity = static_cast<int>(unit(rng) * 101) % 101;
        fake.script.push_back(answer(modes[mode], intensity));
        valid = true;
      } else if (r < 0.7) {
        fake.script.push_back(ok("{\"mode\": \"ACT"));
      } else if (r < 0.8) {
        fake.script.push_back(answer("ACTIVE", 101 + static_cast<int>(100 * unit(rng))));
      } else if (r < 0.9) {
        fake.script.push_back(failure("timeout"));
      } else {
        fake.script.push_back(failure("connection refused"));
      }
      bad += !valid;
      const double T = 5.0 + 6.0 * (unit(rng) - 0.5);
      const double C = 1000.0 + 300.0 * (unit(rng) - 0.5);
      ref.poll(min_agent ? T : C, min_agent ? 5.0 : 1000.0);
      auto p = poll(op, 60.0 * (i + 1), C, T);
      INFO("poll " << i);
      REQUIRE(p.u >= 0.0);
      REQUIRE(p.u <= 100.0);
      if (i > 0) REQUIRE(std::abs(p.u - sent) <= step + 1e-9);  // the first request is not slewed
      sent = p.u;
      REQUIRE(p.rec["u_extra"] == ref.last().u_extra);
      REQUIRE(p.rec["e_int"] == ref.last().e_int);
      if (!valid) REQUIRE(p.u == ref.rule_proposal());
      // What the agent sent is what the next anti-windup looks at.
      ref.note_sent(p.u);
      // Mostly this agent wins; sometimes another one sets the MV (which
      // neither the slew nor the hold looks at).
      const double applied = unit(rng) < 0.7 ? p.u : 100.0 * unit(rng);
      op.applied(0, applied);
      ref.track(applied);
    }
    CHECK(op.counters()["llm_polls"] == 3000);
    CHECK(op.counters()["fallthroughs"] == bad);
  }
}

TEST_CASE("llm: parameters") {
  const json ok_params = tc5(true);
  CHECK(error_key(ok_params) == "<no error>");
  auto with = [&](const std::string& k, const json& v) {
    json p = ok_params;
    p[k] = v;
    return p;
  };
  json no_ti = tc5(true);
  no_ti.erase("Ti");
  no_ti.erase("lever_b");  // Lever B is on by default for this operator
  CHECK(error_key(no_ti) == "Ti");
  no_ti["lever_b"] = false;
  CHECK(error_key(no_ti) == "<no error>");
  CHECK(error_key(with("history", 1)) == "history");
  CHECK(error_key(with("history", 2.5)) == "history");
  CHECK(error_key(with("oscillation_flips", 0)) == "oscillation_flips");
  CHECK(error_key(with("max_tokens", 0)) == "max_tokens");
  CHECK(error_key(with("backend", "")) == "backend");
  CHECK(error_key(with("guard", 1)) == "guard");
  CHECK(error_key(with("constraint", "both")) == "constraint");
}

TEST_CASE("llm: the templates are named in the params and checked at create time") {
  CHECK(error_key(tc5()) == "<no error>");
  json none = tc5();
  none.erase("prompts");
  CHECK(error_key(none) == "prompts");
  json missing_state = tc5();
  missing_state["prompts"].erase("state");
  CHECK(error_key(missing_state) == "prompts.state");

  json undeclared = tc5();
  undeclared["prompts"]["state"] = "nope";
  CHECK(error_key(undeclared) == "prompts.state");
  CHECK_THAT(error_message(undeclared),
             Catch::Contains("no prompt template named 'nope'") && Catch::Contains("operator_identity"));

  json own = tc5();
  own["prompts"]["state"] = "mine";
  const json bad = {{"mine", "mode = {{recommended_mode}}\n  v = {{vv:+.3f}}\n"}};
  CHECK(error_key(own, bad) == "prompts.state");
  CHECK_THAT(error_message(own, bad),
             Catch::StartsWith("mine.txt:2:7: unknown placeholder 'vv'; expected one of ") &&
                 Catch::Contains("abs_v, alpha, alpha_pct, answered_modes"));
  CHECK_THAT(error_message(own, {{"mine", "{{alpha:d}}"}}),
             Catch::StartsWith("mine.txt:1:1: format ':d' does not suit the number 'alpha'"));
  CHECK_THAT(error_message(own, {{"mine", "{{#alpha}}x{{/alpha}}"}}),
             Catch::StartsWith("mine.txt:1:1: 'alpha' is a number; a section needs a flag or a text"));
  CHECK(error_key(own, {{"mine", "{{#oscillating}}x{{/oscillating}} {\"mode\": 1}"}}) == "<no error>");
}

TEST_CASE("llm: a template of one's own renders the same values, and the request carries them as data") {
  FakeHost fake;
  json params = cc1000();
  params["prompts"]["state"] = "mine";
  const std::string mine =
      "{{name}} sees {{cv}} = {{y:.1f}} {{unit}}; the rule says {{recommended_mode}} at {{alpha:.2f}}"
      "{{#oscillating}}, oscillating{{/oscillating}}.\n";
  auto op = make(fake, params, "cc_1000", 60.0, 50.0, {{"mine", mine}});
  poll(op, 60, 1025.0, 10.0);  // v = 25 of PB 100: ACTIVE, alpha 0.75
  CHECK(fake.last_state() == "cc_1000 sees C = 1025.0 ppm; the rule says ACTIVE at 0.75.");
  const json ctx = fake.last_request().at("context");
  CHECK(ctx.at("recommended_mode") == "ACTIVE");
  CHECK(ctx.at("alpha") == 0.75);
  CHECK(ctx.at("oscillating") == false);
  CHECK(ctx.at("v") == 25.0);
  CHECK(ctx.at("y") == 1025.0);
  CHECK(ctx.at("sp") == 1000.0);
  CHECK(ctx.at("pb") == 100.0);
  CHECK(ctx.at("t") == 60);
  CHECK(ctx.at("flips") == 0);
  CHECK(ctx.at("history_size") == 1);
  CHECK(ctx.at("recommended_modes") == "A");
  CHECK(ctx.at("relation") == "<=");
  CHECK(ctx.at("push_up") == true);
  // Every placeholder the plugin offers, each with a value, but Lever C's,
  // which travel only when it is on.
  const auto& fields = LlmOperator::prompt_fields();
  const std::set<std::string> lever_c = {"hysteresis", "mode_in_force", "continuous_target"};
  CHECK(ctx.size() == fields.size() - lever_c.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    INFO(fields[i].name);
    if (lever_c.count(fields[i].name)) {
      CHECK_FALSE(ctx.contains(fields[i].name));
      continue;
    }
    REQUIRE(ctx.contains(fields[i].name));
    CHECK_FALSE(ctx.at(fields[i].name).is_null());
  }
  // The shipped identity template still renders beside it.
  CHECK(fake.last_request()["messages"][1]["content"].get<std::string>().find("C <= 1000 ppm") != std::string::npos);
}

TEST_CASE("llm: the memory line and the unit follow the agent's settings") {
  FakeHost fake;
  json params = tc0();  // lever_b off
  params["unit"] = "";
  auto op = make(fake, params, "tc_0");
  poll(op, 60, 0, -0.5);
  const std::string state = fake.last_state();
  CHECK(has_line(state, "  u_extra applied  : +0.00 %  (already added; Ti = 0 s)"));
  CHECK(has_line(state, "  (the integral memory is switched off for this agent)"));
  CHECK(has_line(state, "  measurement = -0.50 "));
  const std::string identity = fake.last_request()["messages"][1]["content"];
  CHECK(has_line(identity, "  controlled CV     : T"));
  CHECK(has_line(identity, "  constraint        : T >= 0   (safe side; satisfied by a small MV)"));

  FakeHost other;
  auto with_memory = make(other, tc5(true));
  poll(with_memory, 60, 0, 4.5);
  CHECK_FALSE(has_line(other.last_state(), "  (the integral memory is switched off for this agent)"));
  CHECK(has_line(other.last_request()["messages"][1]["content"], "  controlled CV     : T [degC]"));
  // The blank line between the MEMORY and RECENT HISTORY blocks either way.
  CHECK(state.find("this agent)\n\nRECENT HISTORY") != std::string::npos);
  CHECK(other.last_state().find("Ti = 100 s)\n\nRECENT HISTORY") != std::string::npos);
}

// Defined by ARCMAS_PLUGIN in llm.cpp, which this test compiles in.
extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

TEST_CASE("llm: through the C ABI") {
  const arcmas_plugin_descriptor* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_OPERATOR);
  CHECK(std::string(d->name) == "llm");
  const json schema = json::parse(d->param_schema);
  CHECK(schema["additionalProperties"] == false);
  for (const char* k : {"cv", "sp", "constraint", "u_idle", "u_saturate", "pb", "rate_max",
                        "lever_b", "Ti", "unit", "mv_label", "backend", "history",
                        "oscillation_flips", "max_tokens", "safety_override", "guard", "prompts"})
    CHECK(schema["properties"].contains(k));
  FakeHost fake;
  const std::string ctx = context("cc_1000", 60.0, 0.0).raw().dump();
  arcmas_instance h = d->create(&fake.raw, cc1000().dump().c_str(), ctx.c_str());
  REQUIRE(h != nullptr);
  auto* vt = static_cast<const arcmas_operator_vtable*>(d->vtable);
  CHECK(json::parse(vt->describe(h)) == json{{"log", "every_poll"},
                                              {"concurrent", true},
                                              {"may_block", false},
                                              {"cv", "C"},
                                              {"constraint", "upper"},
                                              {"u_idle", 0.0},
                                              {"u_saturate", 100.0},
                                              {"request_range", {0.0, 100.0}}});
  CHECK(vt->applied(h, 0, 0.0) == ARCMAS_OK);
  fake.script = {answer("ACTIVE", 25)};
  double s[] = {1000.0, 10.0, 5.0, 1000.0, 0.0, 50.0};
  arcmas_observation o{60'000'000, s, 6};
  arcmas_proposal p{};
  CHECK(vt->propose(h, &o, &p) == ARCMAS_OK);
  CHECK(p.u == 25.0);
  CHECK(std::string(p.mode_name) == "ACTIVE");
  CHECK(json::parse(vt->record(h))["t"] == 60.0);
  CHECK(json::parse(vt->counters(h))["llm_polls"] == 1);
  // A fatal reply becomes a failed call with the reason, not a crash.
  fake.script = {failure("no recorded answer", ARCMAS_FATAL)};
  CHECK(vt->propose(h, &o, &p) == ARCMAS_ERROR);
  CHECK(std::string(d->last_error(h)).find("no recorded answer") != std::string::npos);
  d->destroy(h);
}

namespace {

/** An answer that follows the rule, as the emulated stand-in gives it:
 *  tc5()'s band (T >= 5, pb 2) at the measured T. */
Scripted faithful(double T) {
  const double v = 5.0 - T;
  const int mode = rule::mode_of(v, 2.0);
  return answer(rule::mode_name(mode), sdk::band::intensity_percent(rule::alpha_of(v, 2.0)));
}

int mode_flips(const std::vector<Poll>& ps) {
  int n = 0;
  for (std::size_t i = 1; i < ps.size(); ++i) n += ps[i].mode != ps[i - 1].mode;
  return n;
}

}  // namespace

TEST_CASE("llm: Lever C's hysteresis keeps the mode in force on a scripted CV crossing") {
  // tc5(): T >= 5, pb 2 (zones IDLE v < -1, SATURATED v > 1), fan 100 -> 0.
  // The CV wanders about the SATURATED edge (T = 4), rises through the
  // band, falls back past it, then climbs past the IDLE edge (T = 6).
  const std::vector<double> crossing{3.5, 4.1, 3.9, 4.1, 3.9, 4.2, 4.4, 4.6, 3.8, 3.4, 6.2, 5.8, 5.4};
  json with = tc5();
  with["hysteresis"] = 0.5;
  with["prompts"]["state"] = "operator_state_leverc";
  const json leverc = {{"operator_state_leverc", read_text(prompt_path("operator_state_leverc.txt"))}};
  FakeHost fa, fb;
  auto plain = make(fa, tc5());
  auto held = make(fb, with, "tc_5", 60.0, 50.0, leverc);
  std::vector<Poll> a, b;
  for (std::size_t i = 0; i < crossing.size(); ++i) {
    fa.script = {faithful(crossing[i])};
    fb.script = {faithful(crossing[i])};
    a.push_back(poll(plain, 60.0 * (i + 1), 0, crossing[i]));
    b.push_back(poll(held, 60.0 * (i + 1), 0, crossing[i]));
  }
  // Without it the proposal follows every answer: five flips in the
  // wander about T = 4 alone.
  CHECK(a[1].mode == "ACTIVE");
  CHECK(a[1].u == 5.0);  // v = 0.9: ACTIVE 95
  CHECK(mode_flips(a) == 8);
  CHECK_FALSE(a[1].rec.contains("held"));
  // With a margin of 0.5 K, SATURATED is left only for v < 0.5 (T > 4.5).
  for (std::size_t i = 0; i < 7; ++i) {
    INFO("poll " << i << " at T = " << crossing[i]);
    CHECK(b[i].mode == "SATURATED");
    CHECK(b[i].u == 0.0);
  }
  CHECK(b[1].rec["held"] == true);
  CHECK(b[1].rec["mode"] == "ACTIVE");  // the answer is logged as given
  CHECK(b[0].rec["held"] == false);
  CHECK(b[7].mode == "ACTIVE");  // T = 4.6: v = 0.4
  CHECK(b[7].u == 30.0);
  // Back to T = 3.8 (v = 1.2): the answer says SATURATED, but ACTIVE is
  // left only for v > 1.5; ACTIVE at the rule's alpha (1 there) holds.
  CHECK(b[8].mode == "ACTIVE");
  CHECK(b[8].rec["held"] == true);
  CHECK(b[8].u == 0.0);
  CHECK(b[9].mode == "SATURATED");  // T = 3.4: v = 1.6
  // Past the IDLE edge at T = 6.2 (v = -1.2); IDLE is left only for
  // v > -0.5, so T = 5.8 stays IDLE and T = 5.4 goes ACTIVE.
  CHECK(b[10].mode == "IDLE");
  CHECK(b[11].mode == "IDLE");
  CHECK(b[11].u == 100.0);
  CHECK(a[11].u == 90.0);  // without it: ACTIVE 10
  CHECK(b[12].mode == "ACTIVE");
  CHECK(b[12].u == 70.0);
  CHECK(mode_flips(b) == 4);
  // The request says what is in force and the margin, as data and in the text.
  const json ctx = fb.last_request().at("context");
  CHECK(ctx.at("hysteresis") == 0.5);
  CHECK(ctx.at("mode_in_force") == "IDLE");
  CHECK(ctx.at("continuous_target") == false);
  CHECK(fb.last_state().find("mode in force     : IDLE") != std::string::npos);
  CHECK(fb.last_state().find("\"u_target\"") == std::string::npos);  // not asked for
  CHECK_FALSE(fa.last_request().at("context").contains("mode_in_force"));
}

TEST_CASE("llm: Lever C's continuous target, with Lever B's term added and its hold") {
  // cc1000 with Lever B: dt 60 s, Ti 600 s, pb 100: K_i = 1/600 per ppm s.
  json p = cc1000(true);
  p["continuous_target"] = true;
  FakeHost fake;
  auto op = make(fake, p, "cc_1000");
  auto target = [](double u, const std::string& mode = "ACTIVE", int intensity = 75) {
    return ok(json{{"mode", mode}, {"intensity", intensity}, {"rationale", "t"}, {"u_target", u}}.dump());
  };
  fake.script = {target(40.25), answer("ACTIVE", 75), target(100.5), target(100.0), target(95.0),
                 target(0.0, "IDLE", 0)};
  // C = 1025: v = 25; e_int 1500 after the first poll, u_extra 2.5.
  auto q = poll(op, 60, 1025.0, 10.0);
  CHECK(q.rec["u_extra"] == Approx(2.5));
  CHECK(q.u == Approx(42.75));  // the target, not Lever A's 75, plus u_extra
  CHECK(q.rec["u_target"] == 40.25);
  CHECK(q.rec["intensity"] == 75);
  q = poll(op, 120, 1025.0, 10.0);  // no target: Lever A, as always
  CHECK(q.u == Approx(80.0));
  CHECK(q.rec["u_target"].is_null());
  q = poll(op, 180, 1025.0, 10.0);  // 100.5 is past u_saturate: out of range, the rule value
  CHECK(q.rec["fallback_reason"] == "out_of_range");
  CHECK(q.u == Approx(82.5));
  q = poll(op, 240, 1025.0, 10.0);  // 100 + 10: clipped to the MV's range
  CHECK(q.rec["e_int"] == Approx(6000.0));
  CHECK(q.u == 100.0);
  // Sent at u_saturate and still unsafe: Lever B holds its integral, and
  // the target is nudged by the same term (95 + 10, clipped).
  q = poll(op, 300, 1025.0, 10.0);
  CHECK(q.rec["e_int"] == Approx(6000.0));
  CHECK(q.u == 100.0);
  // C = 900: v = -100 bleeds the integral to 0; IDLE's target 0.
  q = poll(op, 360, 900.0, 10.0);
  CHECK(q.rec["e_int"] == 0.0);
  CHECK(q.u == 0.0);
  // The schema sent offers u_target; the context says it is asked for.
  CHECK(fake.last_request()["schema"] == LlmOperator::answer_schema(true));
  CHECK(fake.last_request()["context"]["continuous_target"] == true);

  // Off, the same answer is a schema violation and the schema sent has no u_target.
  FakeHost off_host;
  auto off = make(off_host, cc1000(true), "cc_1000");
  off_host.script = {target(40.25)};
  q = poll(off, 60, 1025.0, 10.0);
  CHECK(q.rec["fallback_reason"] == "schema");
  CHECK(q.u == Approx(77.5));  // the rule value, 75 + 2.5
  CHECK_FALSE(off_host.last_request()["schema"]["properties"].contains("u_target"));
}

TEST_CASE("llm: Lever C's parameters are bounded") {
  auto with = [](const std::string& k, const json& v) {
    json p = tc5();
    p[k] = v;
    return p;
  };
  CHECK(error_key(with("hysteresis", -0.1)) == "hysteresis");
  CHECK(error_key(with("hysteresis", 2.01)) == "hysteresis");  // past pb = 2
  CHECK_THAT(error_message(with("hysteresis", 3)), Catch::Contains("must be within 0..pb (pb = 2), got 3"));
  CHECK(error_key(with("hysteresis", 2)) == "<no error>");
  CHECK(error_key(with("continuous_target", "yes")) == "continuous_target");
  CHECK(error_key(with("continuous_target", true)) == "<no error>");
}

/* ---- the plain answer read without a tree ------------------------------- */

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

#include "plain_answer.hpp"

namespace {

/** Whether the full path (parse, then the built-in schema) takes @p text. */
bool schema_accepts(const std::string& text, bool with_target, json& doc) {
  try {
    doc = json::parse(text);
  } catch (const json::exception&) {
    return false;
  }
  const json schema_json = LlmOperator::answer_schema(with_target);
  valijson::Schema schema;
  valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
  valijson::adapters::NlohmannJsonAdapter schema_adapter(schema_json);
  parser.populateSchema(schema_adapter, schema);
  valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::adapters::NlohmannJsonAdapter target(doc);
  return validator.validate(schema, target, nullptr);
}

}  // namespace

TEST_CASE("llm: an answer read on the plain path is one the schema takes, with the same values") {
  namespace la = arcmas::plugins::llm_answer;
  const std::string why(200, 'w');
  const std::vector<std::string> answers = {
      R"({"mode":"IDLE","intensity":0,"rationale":"[emulated] stay idle."})",
      R"({"intensity":100,"mode":"SATURATED","rationale":""})",
      R"(  { "mode" : "ACTIVE" ,"intensity": 35, "rationale":"x" }
)",
      R"({"mode":"ACTIVE","intensity":35,"rationale":")" + why + R"("})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":")" + why + R"(w"})",  // 201 characters
      R"({"mode":"ACTIVE","intensity":35.0,"rationale":"a fraction"})",
      R"({"mode":"ACTIVE","intensity":101,"rationale":"too much"})",
      R"({"mode":"ACTIVE","intensity":-1,"rationale":"negative"})",
      R"({"mode":"ACTIVE","intensity":035,"rationale":"leading zero"})",
      R"({"mode":"active","intensity":35,"rationale":"lower case"})",
      R"({"mode":"ACTIVE","intensity":35})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"twice","mode":"IDLE"})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"extra","why":1})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"esc \"q\""})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"caf\u00e9"})",
      "{\"mode\":\"ACTIVE\",\"intensity\":35,\"rationale\":\"caf\xc3\xa9\"}",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":42.5})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":-0.0})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":1e2})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":-0})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":1.})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":01})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t","u_target":"5"})",
      R"({"mode":"ACTIVE","intensity":35,"rationale":"t"} trailing)",
      R"(```json
{"mode":"IDLE","intensity":0,"rationale":"fenced"}
```)",
      "{}", "", "[]", "null"};
  int plain_read = 0;
  for (bool with_target : {false, true})
    for (const auto& text : answers) {
      INFO(text << " (u_target offered: " << with_target << ")");
      const auto plain = la::read_plain_answer(text, with_target);
      if (!plain) continue;
      ++plain_read;
      json doc;
      REQUIRE(schema_accepts(text, with_target, doc));
      CHECK(plain->mode == doc.at("mode").get<std::string>());
      CHECK(plain->intensity == doc.at("intensity").get<int>());
      CHECK(plain->rationale == doc.at("rationale").get<std::string>());
      CHECK(plain->u_target.has_value() == doc.contains("u_target"));
      if (plain->u_target) {  // the same double, the sign of a zero included
        CHECK(*plain->u_target == doc.at("u_target").get<double>());
        CHECK(std::signbit(*plain->u_target) == std::signbit(doc.at("u_target").get<double>()));
      }
    }
  // The plain kind: the first four answers, and the four with a numeric
  // u_target where it is offered.
  CHECK(plain_read == 4 + 4 + 4);
  CHECK_FALSE(la::read_plain_answer(answers[0] + std::string(70000, ' '), false));  // long: the full way
  CHECK_FALSE(la::read_plain_answer(answers[4], false));   // past maxLength
  CHECK_FALSE(la::read_plain_answer(answers[16], false));  // u_target not offered
}

TEST_CASE("an agent whose record is not kept tells the host it does not read the request's hash") {
  // A host of the current layout (call_llm2) that keeps the flags each call
  // came with: ARCMAS_LLM_CALL_HASH_UNREAD only when the context says the
  // agent's records are not kept, nothing when it says they are or is silent.
  struct FlagHost {
    std::vector<uint32_t> flags;
    std::string text = json{{"mode", "IDLE"}, {"intensity", 0}, {"rationale", "test"}}.dump();
    arcmas_host raw{};
  } host;
  host.raw.struct_size = sizeof(arcmas_host);
  host.raw.ctx = &host;
  host.raw.call_llm2 = [](void* ctx, const char*, const char*, arcmas_llm_reply2* reply) -> int32_t {
    auto& self = *static_cast<FlagHost*>(ctx);
    self.flags.push_back(ARCMAS_LLM_REPLY2_HAS(reply->struct_size, call_flags) ? reply->call_flags : 999u);
    reply->status = ARCMAS_OK;
    reply->reason = ARCMAS_LLM_REASON_NONE;
    reply->text = self.text.c_str();
    reply->error = "";
    reply->latency_s = 0;
    reply->attempts = 1;
    reply->request_hash = "";
    return ARCMAS_OK;
  };
  const json params = tc5();
  for (const json& records : {json(), json(true), json(false)}) {
    INFO("records " << records.dump());
    json doc = context("tc_5", 60.0, 50.0).raw();
    if (!records.is_null()) doc["records"] = records;
    sdk::Host h(&host.raw);
    LlmOperator op(sdk::Params(params), sdk::Context(doc), h);
    std::vector<double> s{1000.0, 7.0, 5.0, 1000.0, 0.0, 50.0};
    op.propose(sdk::Observation{0, s.data(), s.size()});
    REQUIRE_FALSE(host.flags.empty());
    CHECK(host.flags.back() == (records == json(false) ? ARCMAS_LLM_CALL_HASH_UNREAD : 0u));
  }
}
