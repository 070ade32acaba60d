#include <catch2/catch.hpp>

#include <dlfcn.h>

#include <array>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "cowbarn_arc.hpp"

using arcmas::plugins::CowbarnArc;
using arcmas::plugins::PiBlock;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

const std::vector<std::string> kSignals{"C", "T", "u0", "sp_tc_5",
                                        "sp_cc_1000", "sp_tc_20", "sp_tc_0", "sp_cc_3000",
                                        "sp_tc_heater"};
enum { C,
       T,
       U0,
       SP_TC5,
       SP_CC1000,
       SP_TC20,
       SP_TC0,
       SP_CC3000,
       SP_HEATER,
       N_SIGNALS };

json controller_context(double period_s = 10.0) {
  return {{"name", "cowbarn_arc"},
          {"signals", kSignals},
          {"period_s", period_s},
          {"sample_period_s", 1.0},
          {"seed", 7},
          {"agents", json::array()},
          {"mvs", {"u1", "u2"}},
          {"initial_mv", {{"u1", 50.0}, {"u2", 0.0}}}};
}

CowbarnArc make(const json& params = json::object(), const json& ctx = controller_context()) {
  sdk::Host host(nullptr);
  return CowbarnArc(sdk::Params(params), sdk::Context(ctx), host);
}

struct Out {
  double mv[2];
  int32_t winner[2];
  int32_t conditioned[2];  // kClip (7) when the clip changed the value, else -1
};

Out step(CowbarnArc& c, const std::array<double, N_SIGNALS>& s) {
  Out o{};
  o.conditioned[0] = o.conditioned[1] = -1;
  sdk::ArbitrationInput in{0, nullptr, 0, s.data(), s.size()};
  sdk::ArbitrationOutput out{o.mv, o.winner, 2, o.conditioned};
  c.step(in, out);
  return o;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Deterministic, varied inputs: random walks with occasional jumps, so that
// every element of the chain wins now and then.
class Inputs {
 public:
  explicit Inputs(std::uint64_t seed) : rng_(seed) {}
  std::array<double, N_SIGNALS> next() {
    s_[C] = clamp(s_[C] + 60.0 * gauss() + (jump() ? 800.0 * gauss() : 0.0), 380.0, 4000.0);
    s_[T] = clamp(s_[T] + 0.6 * gauss() + (jump() ? 8.0 * gauss() : 0.0), -10.0, 35.0);
    if (jump()) s_[U0] = 100.0 * uniform() - 10.0;
    if (jump()) s_[SP_TC20] = 18.0 + 4.0 * uniform();
    if (jump()) s_[SP_HEATER] = 8.0 + 6.0 * uniform();
    return s_;
  }

 private:
  double gauss() { return std::normal_distribution<double>(0.0, 1.0)(rng_); }
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  bool jump() { return uniform() < 0.03; }
  static double clamp(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi
                                                                                    : v; }

  std::mt19937_64 rng_;
  std::array<double, N_SIGNALS> s_{1000.0, 15.0, 50.0, 5.0, 1000.0, 20.0, 0.0, 3000.0, 10.0};
};

}  // namespace

TEST_CASE("cowbarn_arc: describe") {
  CHECK(make().describe() ==
        json{{"elements", {"u0", "tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater", "clip"}},
             {"conditioning", {"clip"}}});
}

TEST_CASE("cowbarn_arc: defaults are the paper's SIMC table") {
  auto c = make();
  CHECK(c.loop(CowbarnArc::kTc5).Kc() == -14.02);
  CHECK(c.loop(CowbarnArc::kTc5).Ti() == 334.0);
  CHECK(c.loop(CowbarnArc::kCc1000).Kc() == -0.173);
  CHECK(c.loop(CowbarnArc::kCc3000).Ti() == 387.0);
  CHECK(c.loop(CowbarnArc::kTcHeater).Kc() == 18.08);
  CHECK(c.loop(CowbarnArc::kTcHeater).Tt() == 334.0);
  CHECK(c.loop(CowbarnArc::kTc0).dt() == 10.0);
  CHECK(c.loop(CowbarnArc::kTc20).integrator() == 50.0);
  CHECK(c.loop(CowbarnArc::kTcHeater).integrator() == 0.0);
}

TEST_CASE("cowbarn_arc: three steps by hand") {
  auto c = make();
  const double dt = 10.0, Kt = -14.02, Kcc = -0.173, Kh = 18.08, Tit = 334.0, Tic = 387.0;
  std::array<double, N_SIGNALS> s{800.0, 12.0, 50.0, 5.0, 1000.0, 20.0, 0.0, 3000.0, 10.0};

  // Step 1: every fan loop proposes away from u0 = 50 in the losing direction
  // (tc_5: 148.14, cc_1000: 15.4, tc_20: -62.16, tc_0: 218.24, cc_3000: -330.6),
  // so u0 keeps u1; the heater asks for -36.16 and is clipped to 0.
  auto o = step(c, s);
  CHECK(o.mv[0] == 50.0);
  CHECK(o.winner[0] == 0);
  CHECK(o.conditioned[0] == -1);
  CHECK(o.mv[1] == 0.0);
  CHECK(o.winner[1] == 6);  // the clip conditions tc_heater's value; it does not win
  CHECK(o.conditioned[1] == 7);
  CHECK(c.loop(CowbarnArc::kTc5).u_raw() == Approx(148.14));
  CHECK(c.loop(CowbarnArc::kTcHeater).u_raw() == Approx(-36.16));
  // Applied = I for every loop: the integrators stay put.
  for (int k = 0; k < CowbarnArc::kLoops; ++k)
    CHECK(c.loop(CowbarnArc::Loop(k)).integrator() ==
          Approx(k == CowbarnArc::kTcHeater ? 0.0 : 50.0).margin(1e-9));

  // Step 2: too warm; tc_20 asks for 50 + 14.02*2 = 78.04 and wins the MAX.
  s[T] = 22.0;
  o = step(c, s);
  CHECK(o.mv[0] == Approx(78.04));
  CHECK(o.winner[0] == 3);
  CHECK(o.winner[1] == 6);
  CHECK(o.conditioned[1] == 7);
  // tc_20 won, so only the proportional part integrates.
  const double I_tc20 = 50.0 + dt * (Kt / Tit * -2.0);
  CHECK(c.loop(CowbarnArc::kTc20).integrator() == Approx(I_tc20));
  // tc_5 (u_raw = 50 + 14.02*17 = 288.34) is pulled back toward the applied 78.04.
  const double I_tc5 = 50.0 + dt * (Kt / Tit * -17.0 + (78.04 - 288.34) / Tit);
  CHECK(c.loop(CowbarnArc::kTc5).integrator() == Approx(I_tc5));
  const double I_cc1000 = 50.0 + dt * (Kcc / Tic * 200.0 + (78.04 - 15.4) / Tic);
  CHECK(c.loop(CowbarnArc::kCc1000).integrator() == Approx(I_cc1000));
  const double I_heater = 0.0 + dt * (Kh / Tit * -12.0 + (0.0 - -216.96) / Tit);
  CHECK(c.loop(CowbarnArc::kTcHeater).integrator() == Approx(I_heater).margin(1e-9));

  // Step 3: cold, u0 = 95: tc_5 (-14.02*-3 + I_tc5 = 91.40) wins the MIN and
  // nothing later overrides it; the heater asks for 18.08*2 + I_heater.
  s[T] = 8.0;
  s[U0] = 95.0;
  o = step(c, s);
  CHECK(o.mv[0] == Approx(Kt * -3.0 + I_tc5));
  CHECK(o.winner[0] == 1);
  CHECK(o.mv[1] == Approx(Kh * 2.0 + I_heater));
  CHECK(o.winner[1] == 6);
  CHECK((o.conditioned[0] == -1 && o.conditioned[1] == -1));

  auto rec = c.record();
  CHECK(rec["winner"] == json{{"u1", "tc_5"}, {"u2", "tc_heater"}});
  CHECK(rec["u_raw"]["tc_5"] == o.mv[0]);
  CHECK(rec["u_raw"].size() == 6);
}

TEST_CASE("cowbarn_arc: parameters override the defaults") {
  auto c = make({{"tc_20", {{"sp", 21.0}, {"Kc", -10.0}, {"Ti", "5 min"}, {"Tt", 100}}},
                 {"u_max", 80.0}});
  CHECK(c.loop(CowbarnArc::kTc20).Ti() == 300.0);
  CHECK(c.loop(CowbarnArc::kTc20).Tt() == 100.0);
  std::array<double, N_SIGNALS> s{800.0, 30.0, 50.0, 5.0, 1000.0, 0.0, 0.0, 3000.0, 10.0};
  auto o = step(c, s);  // tc_20 asks 50 + 90 = 140 (its own sp 21, not the signal)
  CHECK(o.mv[0] == 80.0);
  CHECK(o.winner[0] == 3);
  CHECK(o.conditioned[0] == 7);
}

TEST_CASE("cowbarn_arc: parameter errors") {
  auto key_of = [](const json& p) -> std::string {
    try {
      make(p);
    } catch (const sdk::ParamError& e) {
      return e.key();
    }
    return "<no error>";
  };
  CHECK(key_of(json::object()) == "<no error>");
  CHECK(key_of({{"tc_5", {{"cv", "T_in"}}}}) == "tc_5.cv");
  CHECK(key_of({{"cc_1000", {{"sp", "sp_cc_1200"}}}}) == "cc_1000.sp");
  CHECK(key_of({{"tc_heater", {{"Ti", 0}}}}) == "tc_heater.Ti");
  CHECK(key_of({{"u0", "u_base"}}) == "u0");
  CHECK(key_of({{"u_min", 60}, {"u_max", 40}}) == "u_max");
}

TEST_CASE("cowbarn_arc: bit-for-bit equal to PiBlocks + the chain written out") {
  auto c = make();
  const double dt = 10.0;
  // The reference: same blocks, chain spelled out independently.
  std::array<PiBlock, 6> pi{PiBlock(-14.02, 334.0, 334.0, dt, 50.0),
                            PiBlock(-0.173, 387.0, 387.0, dt, 50.0),
                            PiBlock(-14.02, 334.0, 334.0, dt, 50.0),
                            PiBlock(-14.02, 334.0, 334.0, dt, 50.0),
                            PiBlock(-0.173, 387.0, 387.0, dt, 50.0),
                            PiBlock(18.08, 334.0, 334.0, dt, 0.0)};
  const int cv[6] = {T, C, T, T, C, T};
  const int sp[6] = {SP_TC5, SP_CC1000, SP_TC20, SP_TC0, SP_CC3000, SP_HEATER};

  Inputs inputs(20240601);
  std::set<int> fan_winners, heater_winners;
  long clips = 0;
  for (int n = 0; n < 20000; ++n) {
    const auto s = inputs.next();
    double r[6];
    for (int k = 0; k < 6; ++k) r[k] = pi[k].propose(s[sp[k]], s[cv[k]]);
    double u = s[U0];
    int w = 0;
    const int order[] = {0, 1, 2, 3, 4};  // tc_5 min, cc_1000/tc_20 max, tc_0 min, cc_3000 max
    const bool is_min[] = {true, false, false, true, false};
    for (int j : order) {
      if (is_min[j] ? r[j] < u : r[j] > u) {
        u = r[j];
        w = j + 1;
      }
    }
    int c1 = -1, c2 = -1;
    if (u < 0.0)
      u = 0.0, c1 = 7;
    else if (u > 100.0)
      u = 100.0, c1 = 7;
    double u2 = r[5];
    const int w2 = 6;
    if (u2 < 0.0)
      u2 = 0.0, c2 = 7;
    else if (u2 > 100.0)
      u2 = 100.0, c2 = 7;
    for (int k = 0; k < 6; ++k) pi[k].applied(k == 5 ? u2 : u);

    const auto o = step(c, s);
    INFO("step " << n);
    REQUIRE(same_bits(o.mv[0], u));
    REQUIRE(same_bits(o.mv[1], u2));
    REQUIRE(o.winner[0] == w);
    REQUIRE(o.winner[1] == w2);
    REQUIRE(o.conditioned[0] == c1);
    REQUIRE(o.conditioned[1] == c2);
    for (int k = 0; k < 6; ++k)
      REQUIRE(same_bits(c.loop(CowbarnArc::Loop(k)).integrator(), pi[k].integrator()));
    fan_winners.insert(w);
    heater_winners.insert(w2);
    clips += (c1 == 7) + (c2 == 7);
  }
  // The inputs exercised the whole chain, and the clip on both MVs.
  CHECK(fan_winners == std::set<int>{0, 1, 2, 3, 4, 5});
  CHECK(heater_winners == std::set<int>{6});
  CHECK(clips > 0);
}

#ifdef ARCMAS_PLUGIN_BUILD_DIR
namespace {

// One built plugin, opened the way the engine opens it.
class Loaded {
 public:
  explicit Loaded(const std::string& name) {
    const std::string path = std::string(ARCMAS_PLUGIN_BUILD_DIR) + "/" + name + ".so";
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle_) FAIL("cannot open " << path << ": " << dlerror());
    auto entry = reinterpret_cast<arcmas_entry_fn>(dlsym(handle_, ARCMAS_ENTRY_SYMBOL));
    REQUIRE(entry != nullptr);
    d = entry();
  }
  ~Loaded() {
    if (handle_) dlclose(handle_);
  }
  Loaded(const Loaded&) = delete;
  Loaded& operator=(const Loaded&) = delete;
  arcmas_instance create(const json& params, const json& context) const {
    const std::string p = params.dump(), c = context.dump();
    arcmas_instance h = d->create(&host_, p.c_str(), c.c_str());
    REQUIRE(h != nullptr);
    return h;
  }
  const arcmas_plugin_descriptor* d{nullptr};

 private:
  void* handle_{nullptr};
  arcmas_host host_{sizeof(arcmas_host), nullptr, nullptr, nullptr, nullptr, nullptr};
};

}  // namespace

TEST_CASE("cowbarn_arc: byte-identical to the pi agents + selector_chain (Architecture B)") {
  Loaded pi_so("pi"), sc_so("selector_chain");
  auto* pi_vt = static_cast<const arcmas_operator_vtable*>(pi_so.d->vtable);
  auto* sc_vt = static_cast<const arcmas_orchestrator_vtable*>(sc_so.d->vtable);

  // The agents, declared in an order different from the chain's.
  struct Agent {
    std::string name, mv, cv;
    double Kc;
    json Ti;
    arcmas_instance h{nullptr};
  };
  std::vector<Agent> agents{{"tc_heater", "u2", "T", 18.08, "334 s"},
                            {"cc_3000", "u1", "C", -0.173, 387},
                            {"cc_1000", "u1", "C", -0.173, 387},
                            {"tc_5", "u1", "T", -14.02, 334},
                            {"tc_20", "u1", "T", -14.02, "334 s"},
                            {"tc_0", "u1", "T", -14.02, 334}};
  json agent_list = json::array();
  for (auto& a : agents) {
    json ctx{{"name", a.name}, {"signals", kSignals}, {"period_s", 10.0}, {"sample_period_s", 1.0}, {"seed", 7}};
    a.h = pi_so.create({{"cv", a.cv}, {"sp", "sp_" + a.name}, {"Kc", a.Kc}, {"Ti", a.Ti}}, ctx);
    agent_list.push_back({{"name", a.name}, {"mv", a.mv}});
    // Before the first poll: the initial applied MV.
    pi_vt->applied(a.h, 0, a.mv == "u1" ? 50.0 : 0.0);
  }
  json sc_ctx = controller_context();
  sc_ctx["name"] = "selector_chain";
  sc_ctx["agents"] = agent_list;
  json network{{"mvs",
                {{"u1",
                  {{{"init", "u0"}},
                   {{"min", {"tc_5"}}},
                   {{"max", {"cc_1000", "tc_20"}}},
                   {{"min", {"tc_0"}}},
                   {{"max", {"cc_3000"}}},
                   {{"clip", {0, 100}}}}},
                 {"u2", {{{"direct", "tc_heater"}}, {{"clip", {0, 100}}}}}}}};
  arcmas_instance sc = sc_so.create(network, sc_ctx);

  auto mono = make();
  // The same elements and conditioning stages (selector_chain also
  // describes its network, which the monolith has no need to).
  const json described = json::parse(sc_vt->describe(sc));
  REQUIRE(described.at("elements") == mono.describe().at("elements"));
  REQUIRE(described.at("conditioning") == mono.describe().at("conditioning"));

  Inputs inputs(77);
  for (int n = 0; n < 20000; ++n) {
    const auto s = inputs.next();
    const arcmas_observation obs{n * 10'000'000LL, s.data(), s.size()};
    std::vector<double> proposals;
    for (auto& a : agents) {
      arcmas_proposal p{};
      REQUIRE(pi_vt->propose(a.h, &obs, &p) == ARCMAS_OK);
      proposals.push_back(p.u);
    }
    double mv[2];
    int32_t winner[2];
    arcmas_arbitration_input in{obs.t_us, proposals.data(), proposals.size(), s.data(), s.size()};
    arcmas_arbitration_output out{mv, winner, 2};
    REQUIRE(sc_vt->arbitrate(sc, &in, &out) == ARCMAS_OK);
    for (auto& a : agents) pi_vt->applied(a.h, obs.t_us, a.mv == "u1" ? mv[0] : mv[1]);

    const auto o = step(mono, s);
    INFO("step " << n);
    REQUIRE(same_bits(o.mv[0], mv[0]));
    REQUIRE(same_bits(o.mv[1], mv[1]));
    REQUIRE(o.winner[0] == winner[0]);
    REQUIRE(o.winner[1] == winner[1]);
    int32_t stage[2] = {-2, -2};
    REQUIRE(sc_vt->conditioned(sc, stage, 2) == ARCMAS_OK);
    REQUIRE(o.conditioned[0] == stage[0]);
    REQUIRE(o.conditioned[1] == stage[1]);
  }
  for (auto& a : agents) pi_so.d->destroy(a.h);
  sc_so.d->destroy(sc);
}
#endif
