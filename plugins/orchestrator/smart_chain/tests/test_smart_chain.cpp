#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "smart_chain_fixture.hpp"

using namespace smart_test;
using arcmas::plugins::SelectorNetwork;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

std::pair<std::string, std::string> error_of(const json& params) {
  try {
    make(params);
  } catch (const sdk::ParamError& e) {
    return {e.key(), e.what()};
  }
  return {"<no error>", ""};
}

std::string rejection(SmartChain& sc, const json& update) {
  try {
    sc.set_tunables(update);
  } catch (const sdk::TunableError& e) {
    return e.what();
  }
  return "<accepted>";
}

// Feed @p n arbitrations 2 s apart from t = 0, T and C moving linearly.
Result ramp(SmartChain& sc, int n, double T0, double dT_per_s, double C0, double dC_per_s,
            const std::map<std::string, double>& p) {
  Result r{};
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * i;
    r = step(sc, t, p, signals(C0 + dC_per_s * t, T0 + dT_per_s * t));
  }
  return r;
}

}  // namespace

TEST_CASE("smart_chain: describe() is selector_chain's, network included") {
  auto sc = make(smart_params());
  const json d = sc.describe();
  CHECK(d["elements"] == json{"u0", "tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater", "clip"});
  CHECK(d["conditioning"] == json{"clip"});
  CHECK(d["network"]["u1"][2] == json{{"stage", 2}, {"selector", "max"}, {"members", {"cc_1000", "tc_20"}}});
}

TEST_CASE("smart_chain: with no dwell and no gain, the network's plain evaluation") {
  auto sc = make(smart_params());
  sdk::Host host(nullptr);
  SelectorNetwork plain(sdk::Params(smart_params()), sdk::Context(context_json()), host, "plain");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-20.0, 120.0), T(-5.0, 25.0), C(500.0, 3500.0);
  for (int i = 0; i < 2000; ++i) {
    std::vector<double> p(kAgents.size());
    for (auto& x : p) x = u(rng);
    const auto sig = signals(C(rng), T(rng), u(rng));
    double a[2], b[2];
    int32_t wa[2], wb[2], ca[2] = {-1, -1}, cb[2] = {-1, -1};
    sdk::ArbitrationInput in{2'000'000LL * i, p.data(), p.size(), sig.data(), sig.size()};
    sdk::ArbitrationOutput oa{a, wa, 2, ca}, ob{b, wb, 2, cb};
    sc.arbitrate(in, oa);
    plain.evaluate(in, in.proposals, ob);
    for (int m = 0; m < 2; ++m) {
      CHECK(a[m] == b[m]);
      CHECK(wa[m] == wb[m]);
      CHECK(ca[m] == cb[m]);
    }
    REQUIRE(sc.network().record() == plain.record());
  }
  const json smart = sc.record()["smart"];
  CHECK(smart["trend"].empty());
  CHECK(smart["held"].empty());
}

TEST_CASE("smart_chain: the trend bias, its window, units and clip") {
  // T falls at 0.06 K/min (0.001 K/s) from 5.5 degC: near tc_5 (sp 5, band 1)
  // and tc_0 (sp 0, band 1) is not.  k_T = 100 s looks 100 s ahead: 0.1 K,
  // a tenth of the band, so 10 % of the full scale, off tc_5's proposal.
  auto sc = make(smart_params(0, 100, 0));
  const auto p = with(idle(), {{"tc_5", 40.0}});
  // The window (60 s = 30 intervals) needs 31 samples: no bias before.
  auto r = ramp(sc, 30, 5.5, -0.001, 800, 0, p);
  CHECK(r.u1 == 40.0);
  CHECK(sc.trend().bias()[agent_index("tc_5")] == 0.0);
  r = ramp(sc, 31, 5.5, -0.001, 800, 0, p);
  CHECK(sc.trend().bias()[agent_index("tc_5")] == Approx(-10.0).epsilon(1e-9));
  CHECK(r.u1 == Approx(30.0).epsilon(1e-9));
  CHECK(r.w1 == "tc_5");
  CHECK(sc.trend().bias()[agent_index("tc_0")] == 0.0);   // T is more than a band above 0
  CHECK(sc.trend().bias()[agent_index("tc_20")] == 0.0);  // T moves away from 20
  CHECK(sc.record()["smart"]["trend"] == json{{"tc_5", sc.trend().bias()[agent_index("tc_5")]}});

  // 500 s: 50 %, clipped to max_bias 25.
  auto strong = make(smart_params(0, 500, 0));
  ramp(strong, 31, 5.5, -0.001, 800, 0, p);
  CHECK(strong.trend().bias()[agent_index("tc_5")] == -25.0);

  // C rising at 0.5 ppm/s toward 1000 from 950 (band 100): k_C = 40 s,
  // 20 ppm ahead, a fifth of the band: +20 % on cc_1000 (a MAX member).
  auto c = make(smart_params(0, 0, 40));
  r = ramp(c, 31, 12, 0, 920, 0.5, with(idle(), {{"cc_1000", 55.0}}));
  CHECK(c.trend().bias()[agent_index("cc_1000")] == Approx(20.0).epsilon(1e-9));
  CHECK(c.trend().bias()[agent_index("cc_3000")] == 0.0);  // C is far below 3000 - 300
  CHECK(r.u1 == Approx(75.0).epsilon(1e-9));
  CHECK(r.w1 == "cc_1000");

  // A rate deadband of 0.02 K/min: of the 0.06 K/min fall, 0.04 counts,
  // 2/3 of the bias without it.
  json with_deadband = smart_params(0, 100, 0);
  with_deadband["trend"]["gains"]["T"]["deadband_per_min"] = 0.02;
  auto db = make(with_deadband);
  ramp(db, 31, 5.5, -0.001, 800, 0, p);
  CHECK(db.trend().bias()[agent_index("tc_5")] == Approx(-10.0 * 2.0 / 3.0).epsilon(1e-9));
  with_deadband["trend"]["gains"]["T"]["deadband_per_min"] = 0.07;  // above the rate: none
  auto db2 = make(with_deadband);
  ramp(db2, 31, 5.5, -0.001, 800, 0, p);
  CHECK(db2.trend().bias()[agent_index("tc_5")] == 0.0);

  // Far from the constraint: no bias.
  auto far = make(smart_params(0, 500, 0));
  ramp(far, 40, 10.0, -0.001, 800, 0, p);
  CHECK(far.trend().bias()[agent_index("tc_5")] == 0.0);
}

TEST_CASE("smart_chain: the guard zeroes pushes that raise the MV while its signal is below the threshold") {
  // C rises toward 3000; T sits at 2.9 degC, below the guard's 3.
  auto sc = make(smart_params(0, 500, 500));
  auto r = ramp(sc, 31, 2.9, 0.0, 2900, 1.0, with(idle(), {{"cc_3000", 60.0}}));
  CHECK(sc.trend().bias()[agent_index("cc_3000")] == 0.0);
  CHECK(sc.trend().guarded()[agent_index("cc_3000")]);
  CHECK(sc.record()["smart"]["guarded"] == json{"cc_1000", "cc_3000"});  // both watch C, near and rising
  CHECK(r.u1 == 60.0);
  // At exactly 3 degC the guard is off and the push applies.
  auto off = make(smart_params(0, 500, 500));
  ramp(off, 31, 3.0, 0.0, 2900, 1.0, with(idle(), {{"cc_3000", 60.0}}));
  CHECK(off.trend().bias()[agent_index("cc_3000")] == 25.0);
  CHECK(!off.trend().guarded()[agent_index("cc_3000")]);
  // A push that lowers the fan is not guarded: T falls toward 0 below 3.
  auto low = make(smart_params(0, 500, 500));
  ramp(low, 31, 0.5, -0.001, 800, 0, with(idle(), {{"tc_0", 40.0}}));
  CHECK(low.trend().bias()[agent_index("tc_0")] == -25.0);
  // No update of the gains reaches the guard.
  sc.set_tunables({{"k_trend_C", 500}, {"k_trend_T", 500}, {"dwell_s", 600}});
  step(sc, 62, with(idle(), {{"cc_3000", 60.0}}), signals(2962, 2.9));
  CHECK(sc.trend().bias()[agent_index("cc_3000")] == 0.0);
}

TEST_CASE("smart_chain: dwell keeps the last winner of a stage while its proposal still binds") {
  auto sc = make(smart_params(30));  // 30 s; takeover margin 10
  const auto sig = signals(800, 12);
  auto r = step(sc, 0, with(idle(), {{"cc_1000", 60.0}, {"tc_20", 40.0}}), sig);
  CHECK((r.u1 == 60.0 && r.w1 == "cc_1000"));
  // tc_20 now asks more, cc_1000 still binds (52 > 50, the stage's input):
  // cc_1000 keeps the stage.
  r = step(sc, 2, with(idle(), {{"cc_1000", 52.0}, {"tc_20", 55.0}}), sig);
  CHECK((r.u1 == 52.0 && r.w1 == "cc_1000"));
  const json held = sc.record()["smart"]["held"];
  REQUIRE(held.size() == 1);
  CHECK(held[0] == json{{"mv", "u1"}, {"stage", 2}, {"holder", "cc_1000"}, {"raw", "tc_20"}, {"u_held", 52.0}, {"u_raw", 55.0}});
  CHECK(sc.record()["u1"][2] == "cc_1000");
  // Still held at 28 s after its last raw win at 0 s; released at 30 s.
  r = step(sc, 28, with(idle(), {{"cc_1000", 52.0}, {"tc_20", 55.0}}), sig);
  CHECK(r.w1 == "cc_1000");
  r = step(sc, 30, with(idle(), {{"cc_1000", 52.0}, {"tc_20", 55.0}}), sig);
  CHECK((r.u1 == 55.0 && r.w1 == "tc_20"));
  // tc_20 now holds; its proposal stops binding (49 < 50): the hold never
  // keeps a proposal on the wrong side of the input, cc_1000 wins.
  r = step(sc, 32, with(idle(), {{"cc_1000", 51.0}, {"tc_20", 49.0}}), sig);
  CHECK((r.u1 == 51.0 && r.w1 == "cc_1000"));
  // Our reading: a raw winner more than the margin beyond the holder takes over.
  r = step(sc, 34, with(idle(), {{"cc_1000", 51.0}, {"tc_20", 61.5}}), sig);
  CHECK((r.u1 == 61.5 && r.w1 == "tc_20"));
  r = step(sc, 36, with(idle(), {{"cc_1000", 61.0}, {"tc_20", 52.0}}), sig);
  CHECK((r.u1 == 52.0 && r.w1 == "tc_20"));  // 9 beyond: within the margin, held
  // A later stage overrides a hold: tc_0 binds below everything.
  r = step(sc, 38, with(idle(), {{"cc_1000", 61.0}, {"tc_20", 52.0}, {"tc_0", 20.0}}), sig);
  CHECK((r.u1 == 20.0 && r.w1 == "tc_0"));
  CHECK(sc.record()["u1"][2] == "tc_20");

  // Dwell 0: the plain selection at once.
  auto plain = make(smart_params(0));
  step(plain, 0, with(idle(), {{"cc_1000", 60.0}, {"tc_20", 40.0}}), sig);
  r = step(plain, 2, with(idle(), {{"cc_1000", 52.0}, {"tc_20", 55.0}}), sig);
  CHECK((r.u1 == 55.0 && r.w1 == "tc_20"));
}

TEST_CASE("smart_chain: a hold band (our reading) keeps a holder a little short of the input") {
  auto sc = make(smart_params(30, 0, 0, 3));  // dwell 30 s, band 3
  const auto sig = signals(800, 12);
  auto r = step(sc, 0, with(idle(), {{"tc_5", 45.0}}), sig);
  CHECK((r.u1 == 45.0 && r.w1 == "tc_5"));
  // tc_5 stops binding (51 > u0's 50) but is within the band: it keeps the stage.
  r = step(sc, 2, with(idle(), {{"tc_5", 51.0}}), sig);
  CHECK((r.u1 == 51.0 && r.w1 == "tc_5"));
  r = step(sc, 4, with(idle(), {{"tc_5", 53.0}}), sig);  // 3 short: outside the band
  CHECK((r.u1 == 50.0 && r.w1 == "u0"));
  r = step(sc, 6, with(idle(), {{"tc_5", 52.9}}), sig);  // back inside, still within dwell
  CHECK((r.u1 == 52.9 && r.w1 == "tc_5"));
  r = step(sc, 30, with(idle(), {{"tc_5", 51.0}}), sig);  // dwell over
  CHECK((r.u1 == 50.0 && r.w1 == "u0"));
  // When another member binds, the band gives the holder nothing.
  step(sc, 32, with(idle(), {{"cc_1000", 60.0}}), sig);
  r = step(sc, 34, with(idle(), {{"cc_1000", 49.0}, {"tc_20", 55.0}}), sig);
  CHECK((r.u1 == 55.0 && r.w1 == "tc_20"));
  // Without a band, no hold short of the input.
  auto strict = make(smart_params(30));
  step(strict, 0, with(idle(), {{"tc_5", 45.0}}), sig);
  r = step(strict, 2, with(idle(), {{"tc_5", 51.0}}), sig);
  CHECK((r.u1 == 50.0 && r.w1 == "u0"));
}

TEST_CASE("smart_chain: tunables declare the paper's bounds and the values in force") {
  auto sc = make(smart_params(0, 0, 120));
  const json t = sc.tunables()["tunables"];
  REQUIRE(t.size() == 3);
  CHECK(t[0]["name"] == "dwell_s");
  CHECK((t[0]["min"] == 10.0 && t[0]["max"] == 600.0 && t[0]["value"] == 0.0 && t[0]["unit"] == "s"));
  CHECK(t[1]["name"] == "k_trend_C");  // the gains in the order of YAML's keys (sorted)
  CHECK((t[1]["min"] == 0.0 && t[1]["max"] == 500.0 && t[1]["value"] == 120.0));
  CHECK(t[2]["name"] == "k_trend_T");
  for (const auto& x : t) CHECK(x.contains("description"));
}

TEST_CASE("smart_chain: set_tunables applies a valid update whole and rejects a bad one whole") {
  auto sc = make(smart_params(0, 0, 0));
  sc.set_tunables({{"dwell_s", 120}, {"k_trend_T", 250.5}});
  CHECK(sc.dwell_s() == 120.0);
  const json before = sc.tunables();
  CHECK(before["tunables"][2]["value"] == 250.5);
  CHECK(before["tunables"][1]["value"] == 0.0);

  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(rejection(sc, {{"dwell_s", 60}, {"memory", 3}}) ==
        "unknown tunable 'memory'; expected one of dwell_s, k_trend_C, k_trend_T");
  CHECK(rejection(sc, {{"dwell_s", 5}}) == "dwell_s: 5 is outside [10, 600]");
  CHECK(rejection(sc, {{"dwell_s", 600.5}}) == "dwell_s: 600.5 is outside [10, 600]");
  CHECK(rejection(sc, {{"dwell_s", 0}}) == "dwell_s: 0 is outside [10, 600]");
  CHECK(rejection(sc, {{"k_trend_C", -1}}) == "k_trend_C: -1 is outside [0, 500]");
  CHECK(rejection(sc, {{"dwell_s", 60}, {"k_trend_T", 501}}) == "k_trend_T: 501 is outside [0, 500]");
  CHECK(rejection(sc, {{"k_trend_T", inf}}) == "k_trend_T: expected a finite number, got null");
  CHECK(rejection(sc, {{"k_trend_T", nan}}) == "k_trend_T: expected a finite number, got null");
  CHECK(rejection(sc, {{"dwell_s", "60 s"}}) == "dwell_s: expected a finite number, got \"60 s\"");
  CHECK(rejection(sc, {{"dwell_s", nullptr}}) == "dwell_s: expected a finite number, got null");
  CHECK(rejection(sc, json::array({1, 2})) == "expected a JSON object {name: number}, got [1,2]");
  CHECK(sc.tunables() == before);
  CHECK(sc.dwell_s() == 120.0);
  // The boundaries themselves are accepted; an empty update changes nothing.
  CHECK(rejection(sc, {{"dwell_s", 10}, {"k_trend_T", 0}, {"k_trend_C", 500}}) == "<accepted>");
  CHECK(rejection(sc, json::object()) == "<accepted>");
  CHECK(sc.dwell_s() == 10.0);
}

TEST_CASE("smart_chain: through the C ABI, tunables and set_tunables are filled") {
  const arcmas_plugin_descriptor* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_ORCHESTRATOR);
  CHECK(std::string(d->name) == "smart_chain");
  // The schema carries selector_chain's stages.
  const json schema = json::parse(d->param_schema);
  CHECK(schema["definitions"].contains("stage"));
  CHECK(schema["properties"]["mvs"]["additionalProperties"]["items"]["$ref"] == "#/definitions/stage");
  arcmas_host host{sizeof(arcmas_host), nullptr, nullptr, nullptr, nullptr, nullptr};
  const std::string params = smart_params(0, 0, 0).dump(), ctx = context_json().dump();
  arcmas_instance h = d->create(&host, params.c_str(), ctx.c_str());
  REQUIRE(h != nullptr);
  auto* vt = static_cast<const arcmas_orchestrator_vtable*>(d->vtable);
  REQUIRE(d->vtable_size >= offsetof(arcmas_orchestrator_vtable, set_tunables) + sizeof vt->set_tunables);
  REQUIRE(vt->tunables != nullptr);
  REQUIRE(vt->set_tunables != nullptr);
  CHECK(json::parse(vt->tunables(h))["tunables"].size() == 3);
  CHECK(vt->set_tunables(h, R"({"dwell_s": 90})") == ARCMAS_OK);
  CHECK(vt->set_tunables(h, R"({"dwell_s": 900})") == ARCMAS_BAD_PARAM);
  CHECK(std::string(d->last_error(h)) == "dwell_s: 900 is outside [10, 600]");
  CHECK(vt->set_tunables(h, R"({"dwell_s": 1e999})") == ARCMAS_BAD_PARAM);
  CHECK(vt->set_tunables(h, R"({"dwell_s": )") == ARCMAS_BAD_PARAM);
  CHECK(std::string(d->last_error(h)).rfind("the update is not valid JSON", 0) == 0);
  CHECK(vt->set_tunables(h, nullptr) == ARCMAS_BAD_PARAM);
  CHECK(json::parse(vt->tunables(h))["tunables"][0]["value"] == 90.0);
  d->destroy(h);
}

TEST_CASE("smart_chain: parameter errors") {
  CHECK(error_of(smart_params()).first == "<no error>");
  auto edit = [](auto f) {
    json p = smart_params();
    f(p);
    return error_of(p);
  };
  auto e = edit([](json& p) { p["dwell"] = 700; });
  CHECK(e == std::pair<std::string, std::string>{"dwell", "must lie in [0, 600] s (0: off), got 700"});
  e = edit([](json& p) { p["dwell"] = "ten"; });
  CHECK(e.first == "dwell");
  e = edit([](json& p) { p["takeover_margin"] = 0; });
  CHECK(e.first == "takeover_margin");
  e = edit([](json& p) { p["hold_band"] = -1; });
  CHECK(e.first == "hold_band");
  e = edit([](json& p) { p["trend"]["agents"]["tc_heater"] = p["trend"]["agents"]["tc_5"]; });
  CHECK(e.first == "trend.agents.tc_heater");
  CHECK(e.second == "agent 'tc_heater' starts its chain (direct): a direct stage has no binding direction");
  e = edit([](json& p) { p["trend"]["agents"]["tc_7"] = p["trend"]["agents"]["tc_5"]; });
  CHECK(e.first == "trend.agents.tc_7");
  e = edit([](json& p) { p["trend"]["agents"]["tc_5"]["cv"] = "u0"; });
  CHECK(e == std::pair<std::string, std::string>{"trend.agents.tc_5.cv", "no gain for CV 'u0' under trend.gains"});
  e = edit([](json& p) { p["trend"]["agents"]["tc_5"]["cv"] = "H"; });
  CHECK(e.first == "trend.agents.tc_5.cv");
  e = edit([](json& p) { p["trend"]["agents"]["tc_5"]["side"] = "below"; });
  CHECK(e.first == "trend.agents.tc_5.side");
  e = edit([](json& p) { p["trend"]["agents"]["tc_5"]["setpoint"] = "sp_x"; });
  CHECK(e.first == "trend.agents.tc_5.setpoint");
  e = edit([](json& p) { p["trend"]["agents"]["tc_5"]["band"] = 0; });
  CHECK(e.first == "trend.agents.tc_5.band");
  e = edit([](json& p) { p["trend"]["window"] = "0.5 s"; });
  CHECK(e.first == "trend.window");
  e = edit([](json& p) { p["trend"]["window"] = 61; });
  CHECK(e == std::pair<std::string, std::string>{
                 "trend.window", "must be a whole number (1 to 10^6) of the orchestrator's periods of 2.0 s, got 61.0 s"});
  e = edit([](json& p) { p["trend"]["max_bias"] = -1; });
  CHECK(e.first == "trend.max_bias");
  e = edit([](json& p) { p["trend"]["gains"]["T"]["value"] = 600; });
  CHECK(e.first == "trend.gains.T.value");
  e = edit([](json& p) { p["trend"]["gains"]["C"]["name"] = "k_trend_T"; });
  CHECK(e.first == "trend.gains.T.name");  // keys in sorted order: C first, then T repeats it
  e = edit([](json& p) { p["trend"]["gains"]["T"]["name"] = "dwell_s"; });
  CHECK(e.first == "trend.gains.T.name");
  e = edit([](json& p) { p["trend"]["gains"]["T"]["deadband_per_min"] = -0.1; });
  CHECK(e.first == "trend.gains.T.deadband_per_min");
  e = edit([](json& p) { p["trend"]["gains"]["Q"] = {{"name", "k_trend_Q"}, {"value", 0}}; });
  CHECK(e.first == "trend.gains.Q");
  e = edit([](json& p) { p["guards"][0]["above"] = 30; });
  CHECK(e.first == "guards.0.above");
  e = edit([](json& p) { p["guards"][0].erase("below"); });
  CHECK(e.first == "guards.0.below");
  e = edit([](json& p) { p["guards"][0]["mv"] = "u9"; });
  CHECK(e.first == "guards.0.mv");
  e = edit([](json& p) { p["guards"][0]["forbid"] = "up"; });
  CHECK(e.first == "guards.0.forbid");
  e = edit([](json& p) { p["guards"][0]["signal"] = "T_true"; });
  CHECK(e.first == "guards.0.signal");
  e = edit([](json& p) { p["mvs"]["u1"][2]["max"][1] = "tc_7"; });  // the shared network's checks
  CHECK(e.first == "mvs.u1.2.max.1");
}
