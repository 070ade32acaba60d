#include <catch2/catch.hpp>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "emulated.hpp"
#include "arcmas/toolkit/band_mode.hpp"
#include "emulated_schema.hpp"

using arcmas::plugins::EmulatedBackend;
using nlohmann::json;
namespace sdk = arcmas::sdk;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

/** A request's "context" as the llm operator fills it: the three values
 *  the stand-in reads (one of them left out with @p drop = "mode", "alpha"
 *  or "osc") among some it does not. */
json context(const std::string& mode, double alpha, bool oscillating, const std::string& drop = "") {
  json c = {{"t", 600}, {"y", 25.21}, {"sp", 25.0}, {"v", 0.21}, {"unit", "degC"}, {"zone", "inside band"}, {"flips", 1}, {"history_size", 4}, {"recommended_modes", "IAA?"}};
  if (drop != "mode") c["recommended_mode"] = mode;
  if (drop != "alpha") c["alpha"] = alpha;
  if (drop != "osc") c["oscillating"] = oscillating;
  return c;
}

/** Rendered text that says the opposite of any context: the stand-in must not read it. */
const char* const kMisleadingText =
    "  zone        : |v| = 9.000 vs PB/2 = 0.500, above band (linear alpha = 1.0000)\n"
    "  recommended mode (from rule)  : SATURATED\n"
    "  oscillating: true\n";

json request(const json& ctx, double timeout_s = -1) {
  json r = {{"messages",
             {{{"role", "system"}, {"content", "system prompt"}},
              {{"role", "user"}, {"content", "identity"}},
              {{"role", "assistant"}, {"content", "Understood."}},
              {{"role", "user"}, {"content", kMisleadingText}}}},
            {"schema", {{"type", "object"}}},
            {"schema_name", "operator_output"},
            {"max_tokens", 200}};
  if (!ctx.is_null()) r["context"] = ctx;
  if (timeout_s >= 0) r["timeout_s"] = timeout_s;
  return r;
}

EmulatedBackend make(const json& params = json::object(), std::uint64_t seed = 1) {
  sdk::Host host(nullptr);
  return EmulatedBackend(sdk::Params(params), sdk::Context(json{{"name", "stub"}, {"seed", seed}}),
                         host);
}

json answer(EmulatedBackend& b, const json& ctx) {
  auto r = b.complete(request(ctx).dump());
  REQUIRE(r.ok);
  return json::parse(r.text);
}

/** The operator_output schema, checked by hand. */
bool schema_valid(const json& a) {
  return a.is_object() && a.size() == 3 && a.contains("mode") && a["mode"].is_string() &&
         (a["mode"] == "IDLE" || a["mode"] == "ACTIVE" || a["mode"] == "SATURATED") &&
         a.contains("intensity") && a["intensity"].is_number_integer() && a["intensity"] >= 0 &&
         a["intensity"] <= 100 && a.contains("rationale") && a["rationale"].is_string() &&
         a["rationale"].get<std::string>().size() <= 200;
}

}  // namespace

TEST_CASE("each context value is read") {
  auto r = EmulatedBackend::read_context(request(context("ACTIVE", 0.4213, false)));
  CHECK(r.mode == std::optional<std::string>("ACTIVE"));
  REQUIRE(r.alpha);
  CHECK(*r.alpha == Approx(0.4213));
  CHECK(r.oscillating == std::optional<bool>(false));
  CHECK(EmulatedBackend::read_context(request(context("IDLE", 0, true))).oscillating == std::optional<bool>(true));
  CHECK_FALSE(EmulatedBackend::read_context(request(context("ACTIVE", 0.5, false, "mode"))).mode);
  CHECK_FALSE(EmulatedBackend::read_context(request(context("ACTIVE", 0.5, false, "alpha"))).alpha);
  CHECK_FALSE(EmulatedBackend::read_context(request(context("ACTIVE", 0.5, false, "osc"))).oscillating);
  // Values of the wrong kind are not read.
  CHECK_FALSE(EmulatedBackend::read_context(request(json{{"recommended_mode", "HIGH"}})).mode);
  CHECK_FALSE(EmulatedBackend::read_context(request(json{{"alpha", "0.5"}})).alpha);
  CHECK_FALSE(EmulatedBackend::read_context(request(json{{"oscillating", 1}})).oscillating);
  CHECK_FALSE(EmulatedBackend::read_context(request(json::array())).mode);
}

TEST_CASE("the rendered text is never read") {
  auto b = make();
  // Every message says SATURATED and oscillating; the context says IDLE.
  CHECK(answer(b, context("IDLE", 0.0, false))["mode"] == "IDLE");
  // Without a context the text alone gets nothing out of the stand-in.
  auto a = answer(b, json());
  CHECK(a["mode"] == "IDLE");
  CHECK_THAT(a["rationale"].get<std::string>(), Catch::StartsWith("[emulated] request lacks the"));
}

TEST_CASE("alpha is answered as the whole percent the shipped template shows") {
  auto b = make();
  // To nearest, halves away from zero (0.125 is exact in binary), clipped to 0..100.
  CHECK(answer(b, context("ACTIVE", 0.125, false))["intensity"] == 13);
  CHECK(answer(b, context("ACTIVE", 0.1249, false))["intensity"] == 12);
  CHECK(answer(b, context("ACTIVE", 0.995, false))["intensity"] == 100);
  CHECK(answer(b, context("ACTIVE", 0.004, false))["intensity"] == 0);
  CHECK(answer(b, context("ACTIVE", 1.2, false))["intensity"] == 100);
  CHECK(answer(b, context("ACTIVE", -0.3, false))["intensity"] == 0);
  // The same rounding as the operator's alpha_pct, for every alpha.
  for (int i = 0; i <= 10000; ++i) {
    const double alpha = i / 10000.0;
    CHECK(answer(b, context("ACTIVE", alpha, false))["intensity"] == arcmas::sdk::band::intensity_percent(alpha));
  }
}

TEST_CASE("the answer follows the rule's mode with alpha as a whole percent") {
  auto b = make();
  auto a = answer(b, context("ACTIVE", 0.123456, false));
  CHECK(a["mode"] == "ACTIVE");
  CHECK(a["intensity"].is_number_integer());
  CHECK(a["intensity"] == 12);
  CHECK(a["rationale"] == "[emulated] CV inside the band; bind proportionally.");
  CHECK(schema_valid(a));
  for (const char* m : {"IDLE", "SATURATED"}) {
    auto x = answer(b, context(m, 1.0, false));
    CHECK(x["mode"] == m);
    CHECK_THAT(x["rationale"].get<std::string>(), Catch::StartsWith("[emulated] "));
    CHECK(schema_valid(x));
  }
  // Field order as a model would write it.
  CHECK_THAT(b.complete(request(context("IDLE", 0, false)).dump()).text,
             Catch::StartsWith("{\"mode\":\"IDLE\",\"intensity\":0,"));
}

TEST_CASE("an oscillating loop gets a moderate ACTIVE answer") {
  auto b = make();
  auto a = answer(b, context("SATURATED", 1.0, true));
  CHECK(a == json{{"mode", "ACTIVE"},
                  {"intensity", 50},
                  {"rationale", "[emulated] oscillating; hold a moderate action."}});
}

TEST_CASE("a missing context value gives a schema-valid IDLE that says so") {
  auto b = make();
  for (const char* drop : {"mode", "alpha", "osc"}) {
    auto a = answer(b, context("ACTIVE", 0.7, false, drop));
    CHECK(a["mode"] == "IDLE");
    CHECK(a["intensity"] == 0);
    CHECK_THAT(a["rationale"].get<std::string>(),
               Catch::StartsWith("[emulated] request lacks the"));
    CHECK(schema_valid(a));
  }
  auto a = answer(b, json());  // no context at all
  CHECK_THAT(a["rationale"].get<std::string>(),
             Catch::Contains("recommended mode") && Catch::Contains("linear alpha") &&
                 Catch::Contains("oscillating"));
  CHECK(schema_valid(a));
}

TEST_CASE("the reply carries one attempt and the configured latency") {
  auto b = make({{"latency_s", 1.25}});
  auto r = b.complete(request(context("ACTIVE", 0.5, false)).dump());
  CHECK(r.ok);
  CHECK(r.attempts == 1);
  CHECK(r.latency_s == 1.25);
}

TEST_CASE("the same request and seed give the same answer, whatever timeout_s") {
  const json params = {{"fault_malformed", 0.25}, {"fault_schema", 0.25}, {"fault_wrong_mode", 0.25}};
  auto b1 = make(params, 5), b2 = make(params, 5);
  for (int i = 0; i < 50; ++i) {
    const json s = context("ACTIVE", i / 50.0, false);
    auto x = b1.complete(request(s).dump());
    auto y = b2.complete(request(s, 1.0 + i).dump());
    CHECK(x.ok == y.ok);
    CHECK(x.text == y.text);
  }
}

TEST_CASE("fault rates of 0.3 give about 30 % faults, the same ones twice") {
  auto run = [](const json& params, std::uint64_t seed) {
    auto b = make(params, seed);
    std::vector<std::string> out;
    for (int i = 0; i < 1000; ++i) {
      auto r = b.complete(request(context("ACTIVE", i / 1000.0, false)).dump());
      out.push_back(r.ok ? r.text : "ERROR " + r.error);
    }
    return out;
  };
  auto clean = run(json::object(), 7);
  struct Case {
    const char* key;
    std::function<bool(const std::string& got, const std::string& clean)> is_fault;
  };
  const std::vector<Case> cases = {
      {"fault_timeout", [](const std::string& g, const std::string&) {
         return g == "ERROR timeout: emulated fault";
       }},
      {"fault_malformed", [](const std::string& g, const std::string&) {
         return json::parse(g, nullptr, false).is_discarded();
       }},
      {"fault_schema", [](const std::string& g, const std::string&) {
         auto j = json::parse(g, nullptr, false);
         return !j.is_discarded() && !schema_valid(j) && j["mode"] == "HIGH";
       }},
      {"fault_wrong_mode", [](const std::string& g, const std::string& c) {
         auto j = json::parse(g, nullptr, false);
         return schema_valid(j) && j["mode"] != json::parse(c)["mode"];
       }},
  };
  for (const auto& c : cases) {
    SECTION(c.key) {
      const json params = {{c.key, 0.3}};
      auto first = run(params, 7), second = run(params, 7), other_seed = run(params, 8);
      int faults = 0, other_faults = 0;
      for (std::size_t i = 0; i < first.size(); ++i) {
        const bool f = first[i] != clean[i];
        if (f) {
          ++faults;
          CHECK(c.is_fault(first[i], clean[i]));
        }
        if (other_seed[i] != clean[i]) ++other_faults;
      }
      CHECK(first == second);
      CHECK(first != other_seed);
      CHECK(faults > 240);
      CHECK(faults < 360);
      CHECK(other_faults > 240);
      CHECK(other_faults < 360);
    }
  }
}

TEST_CASE("the fault kinds have the documented shapes") {
  const json s = context("IDLE", 0.2, false);
  SECTION("malformed") {
    auto r = make({{"fault_malformed", 1.0}}).complete(request(s).dump());
    CHECK(r.ok);
    CHECK(r.text == "{\"mode\": \"IDL");
  }
  SECTION("schema") {
    auto j = json::parse(make({{"fault_schema", 1.0}}).complete(request(s).dump()).text);
    CHECK(j["mode"] == "HIGH");
    CHECK(j["intensity"] == 3);
  }
  SECTION("wrong mode") {
    auto b = make({{"fault_wrong_mode", 1.0}});
    CHECK(json::parse(b.complete(request(s).dump()).text)["mode"] == "SATURATED");
    CHECK(json::parse(b.complete(request(context("SATURATED", 1, false)).dump()).text)["mode"] ==
          "IDLE");
    auto a = json::parse(b.complete(request(context("ACTIVE", 0.4, false)).dump()).text);
    CHECK(a["mode"] == "SATURATED");
    CHECK(schema_valid(a));
    CHECK_THAT(a["rationale"].get<std::string>(), Catch::StartsWith("[emulated] "));
  }
  SECTION("timeout") {
    auto r = make({{"fault_timeout", 1.0}}).complete(request(s).dump());
    CHECK_FALSE(r.ok);
    CHECK_FALSE(r.fatal);
    CHECK(r.error == "timeout: emulated fault");
    CHECK(r.reason == arcmas::sdk::llm::kTimeout);
  }
}

TEST_CASE("bad rates are ParamErrors") {
  auto key_of = [](const json& p) {
    try {
      make(p);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return std::string("<none>");
  };
  CHECK(key_of({{"fault_schema", 1.5}}) == "fault_schema");
  CHECK(key_of({{"fault_timeout", -0.1}}) == "fault_timeout");
  CHECK(key_of({{"fault_timeout", 0.6}, {"fault_malformed", 0.6}}) == "fault_wrong_mode");
  CHECK(key_of({{"latency_s", -1}}) == "latency_s");
  CHECK(key_of({{"fault_timeout", 0.5}, {"fault_malformed", 0.5}}) == "<none>");
}

TEST_CASE("concurrent calls give the same answers as sequential ones") {
  auto b = make({{"fault_malformed", 0.3}, {"fault_wrong_mode", 0.3}}, 11);
  std::vector<std::string> reqs, seq;
  for (int i = 0; i < 60; ++i) {
    reqs.push_back(request(context("ACTIVE", i / 60.0, false)).dump());
    seq.push_back(b.complete(reqs.back()).text);
  }
  std::vector<std::string> par(reqs.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t)
    threads.emplace_back([&, t] {
      for (std::size_t i = static_cast<std::size_t>(t); i < reqs.size(); i += 6)
        par[i] = b.complete(reqs[i]).text;
    });
  for (auto& t : threads) t.join();
  CHECK(par == seq);
}

TEST_CASE("the plugin works through its C descriptor") {
  const auto* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_LLM);
  CHECK(std::string(d->name) == "emulated");
  void* inst = d->create(nullptr, "{}", R"({"name":"stub","seed":3})");
  REQUIRE(inst);
  const auto* vt = static_cast<const arcmas_llm_vtable*>(d->vtable);
  arcmas_llm_reply reply{};
  const std::string req = request(context("SATURATED", 1.0, false)).dump();
  CHECK(vt->complete(inst, req.c_str(), &reply) == ARCMAS_OK);
  CHECK(json::parse(reply.text)["mode"] == "SATURATED");
  CHECK(reply.attempts == 1);
  d->destroy(inst);
}

TEST_CASE("the parameter schema is a strict draft-07 object with described keys") {
  const json s = json::parse(emulated_param_schema);
  CHECK(s["$schema"] == "http://json-schema.org/draft-07/schema#");
  CHECK(s["additionalProperties"] == false);
  for (const auto& [k, v] : s["properties"].items()) CHECK(v.contains("description"));
}

TEST_CASE("Lever C: asked for a continuous target, the answer gives u_target at the rule's exact alpha") {
  auto b = make();
  // A MIN-stage agent (u_idle 100, u_saturate 0): alpha 0.123456 is 12 %
  // as the intensity, 87.6544 on the axis.
  json c = context("ACTIVE", 0.123456, false);
  c["u_idle"] = 100.0;
  c["u_saturate"] = 0.0;
  const json without = answer(b, c);
  CHECK_FALSE(without.contains("u_target"));  // not asked: the answer it always gave
  c["continuous_target"] = false;
  CHECK(answer(b, c) == without);
  c["continuous_target"] = true;
  const json a = answer(b, c);
  CHECK(a["mode"] == "ACTIVE");
  CHECK(a["intensity"] == 12);
  CHECK(a["u_target"].get<double>() == Approx(87.6544).epsilon(1e-12));
  CHECK(a.size() == 4);
  // The ends for IDLE and SATURATED, the midpoint for the oscillation answer.
  json idle = context("IDLE", 0.0, false), sat = context("SATURATED", 1.0, false), osc = context("SATURATED", 1.0, true);
  for (json* x : {&idle, &sat, &osc}) {
    (*x)["u_idle"] = 0.0;
    (*x)["u_saturate"] = 80.0;
    (*x)["continuous_target"] = true;
  }
  CHECK(answer(b, idle)["u_target"] == 0.0);
  CHECK(answer(b, sat)["u_target"] == 80.0);
  CHECK(answer(b, osc)["u_target"] == 40.0);
  // Without both ends there is no axis to place it on.
  osc.erase("u_saturate");
  CHECK_FALSE(answer(b, osc).contains("u_target"));
  const auto r = EmulatedBackend::read_context(request(c));
  CHECK(r.continuous_target);
  CHECK(r.u_idle == std::optional<double>(100.0));
  CHECK(r.u_saturate == std::optional<double>(0.0));
}

TEST_CASE("a canonical context read from its text answers as the parsed context does") {
  // dump() gives the canonical request the host sends, whose context the
  // stand-in reads member by member; dump(2) gives the same request with
  // white space, which it parses whole. Every context here must get the
  // same answer text both ways, faults and Lever C's target included.
  std::vector<json> contexts;
  for (const char* mode : {"IDLE", "ACTIVE", "SATURATED", "HIGH", "idle", ""})
    for (const json& alpha : {json(0.0), json(0.5), json(0.123456789012345), json(1), json(0), json(-0.0),
                              json(1e-300), json(123456789012345678), json("0.5"), json(nullptr), json(true)})
      for (const json& osc : {json(false), json(true), json(1), json("true")}) {
        json c = context(mode, 0.0, false);
        c["alpha"] = alpha;
        c["oscillating"] = osc;
        contexts.push_back(c);
      }
  for (const json& end : {json(0.0), json(-0.0), json(100), json(87.6543210987654), json("100"), json(false)}) {
    json c = context("ACTIVE", 0.3, false);
    c["continuous_target"] = true;
    c["u_idle"] = end;
    c["u_saturate"] = 100.0;
    contexts.push_back(c);
    c["u_saturate"] = end;
    c["u_idle"] = 100.0;
    contexts.push_back(c);
    c["continuous_target"] = 1;
    contexts.push_back(c);
  }
  json escaped = context("ACTIVE", 0.3, false);
  escaped["recommended_mode"] = "ACT\"IVE";
  contexts.push_back(escaped);
  escaped["recommended_mode"] = "IDLE\n";
  contexts.push_back(escaped);
  json nested = context("ACTIVE", 0.3, false);
  nested["recommended_mode"] = json{{"mode", "ACTIVE"}};
  nested["alpha"] = json::array({0.3});
  contexts.push_back(nested);

  for (const json& params : {json::object(), json{{"fault_malformed", 0.2}, {"fault_schema", 0.2}, {"fault_wrong_mode", 0.2}}}) {
    auto b = make(params, 3);
    for (const json& c : contexts) {
      const json req = request(c);
      const auto canonical = b.complete(req.dump());
      const auto parsed = b.complete(req.dump(2));
      CHECK(canonical.ok == parsed.ok);
      CHECK(canonical.text == parsed.text);
      // And what it reads is what read_context reads from the tree.
      const auto r = EmulatedBackend::read_context(req);
      if (params.empty()) CHECK(canonical.text == EmulatedBackend::answer_text(r));
    }
  }
}

TEST_CASE("a context's reals in any form read as the parse reads them, out of range ones included") {
  // Hand-written requests: the context's reals in forms dump() does not
  // write, read without the tree, against the same request with white
  // space, which is parsed whole. An out-of-range real is the parse's to
  // judge either way.
  auto b = make();
  auto outcome = [&b](const std::string& text) {
    try {
      const auto r = b.complete(text);
      return (r.ok ? "ok " : "error ") + r.text + r.error;
    } catch (const std::exception& e) {
      return std::string("threw ") + e.what();
    }
  };
  std::size_t answered = 0;
  for (const char* alpha : {"0.50", "5e-1", "1E0", "0.1000000000000000055511151231257827", "1e400", "-1e400",
                            "1e-400", "-0.0", "12", "0.25"}) {
    const std::string compact = std::string(R"({"context":{"alpha":)") + alpha +
                                R"(,"continuous_target":true,"oscillating":false,"recommended_mode":"ACTIVE","u_idle":)" +
                                alpha + R"(,"u_saturate":100.0},"messages":[]})";
    std::string spaced = compact;
    spaced.insert(1, " ");
    INFO(compact);
    const std::string fast = outcome(compact);
    CHECK(fast == outcome(spaced));
    if (fast.rfind("ok ", 0) == 0) ++answered;
  }
  CHECK(answered >= 7);
}

TEST_CASE("the answer's text is what nlohmann's ordered dump writes for its members") {
  // The answer is written by hand: its bytes must be those that an
  // ordered_json of mode, intensity, rationale and u_target dumps (the
  // form the stand-in's answers always had), for every kind of answer.
  std::vector<EmulatedBackend::Reading> readings;
  for (const char* mode : {"IDLE", "ACTIVE", "SATURATED"})
    for (double alpha : {0.0, 0.123456, 0.5, 0.995, 1.2, -0.3})
      for (bool osc : {false, true})
        for (bool target : {false, true}) {
          EmulatedBackend::Reading r;
          r.mode = mode;
          r.alpha = alpha;
          r.oscillating = osc;
          r.continuous_target = target;
          r.u_idle = 100.0;
          r.u_saturate = alpha > 1 ? 1e-7 : 12.345678901234567;
          readings.push_back(r);
        }
  readings.push_back({});  // every value missing
  EmulatedBackend::Reading no_alpha;
  no_alpha.mode = "ACTIVE";
  no_alpha.oscillating = false;
  readings.push_back(no_alpha);
  std::size_t with_target = 0;
  for (const auto& r : readings) {
    const std::string text = EmulatedBackend::answer_text(r);
    INFO(text);
    const json parsed = json::parse(text);
    nlohmann::ordered_json expected;
    expected["mode"] = parsed.at("mode");
    expected["intensity"] = parsed.at("intensity");
    expected["rationale"] = parsed.at("rationale");
    if (parsed.contains("u_target")) {
      expected["u_target"] = parsed.at("u_target");
      ++with_target;
    }
    CHECK(parsed.size() == expected.size());
    CHECK(text == expected.dump());
  }
  CHECK(with_target > 20);
}
