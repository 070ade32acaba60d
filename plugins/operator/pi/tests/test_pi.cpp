#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "pi.hpp"

using arcmas::plugins::PiBlock;
using arcmas::plugins::PiOperator;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

sdk::Context context(double period_s = 10.0) {
  return sdk::Context(json{{"name", "tc_5"},
                           {"signals", {"C", "T", "sp_tc_5", "u0"}},
                           {"period_s", period_s},
                           {"sample_period_s", 1.0},
                           {"seed", 1}});
}

PiOperator make(const json& params, double period_s = 10.0) {
  sdk::Host host(nullptr);
  return PiOperator(sdk::Params(params), context(period_s), host);
}

std::string error_key(const json& params, double period_s = 10.0) {
  try {
    make(params, period_s);
  } catch (const sdk::ParamError& e) {
    return e.key();
  }
  return "<no error>";
}

sdk::Observation obs(const std::vector<double>& s) { return {0, s.data(), s.size()}; }

}  // namespace

TEST_CASE("PiBlock: three steps by hand") {
  // Kc = 2, Ti = 4, Tt = 8, dt = 1, I0 = 10.
  PiBlock pi(2.0, 4.0, 8.0, 1.0, 10.0);
  // Step 1: e = 1, u_raw = 12; applied 12 -> I = 10 + (0.5*1 + 0) = 10.5
  CHECK(pi.propose(3.0, 2.0) == 12.0);
  pi.applied(12.0);
  CHECK(pi.integrator() == 10.5);
  // Step 2: e = -2, u_raw = 6.5; applied 8 -> I = 10.5 + (-1 + 1.5/8) = 9.6875
  CHECK(pi.propose(0.0, 2.0) == 6.5);
  pi.applied(8.0);
  CHECK(pi.integrator() == 9.6875);
  // Step 3: e = 0.5, u_raw = 10.6875; applied 10.6875 -> I = 9.6875 + 0.25 = 9.9375
  CHECK(pi.propose(1.0, 0.5) == 10.6875);
  pi.applied(10.6875);
  CHECK(pi.integrator() == 9.9375);
}

TEST_CASE("PiBlock: with Tt = Ti the integrator rests at I = u_act, whatever the error") {
  PiBlock pi(-14.02, 334.0, 334.0, 10.0, 37.0);
  for (double e : {0.0, 1.5, -3.25, 7.0}) {
    pi.propose(e, 0.0);
    pi.applied(37.0);
    CHECK(pi.integrator() == Approx(37.0).margin(1e-12));
  }
  // Away from it, I moves toward u_act: dI = dt/Ti * (u_act - I).
  pi.propose(2.0, 0.0);
  pi.applied(47.0);
  CHECK(pi.integrator() == Approx(37.0 + 10.0 / 334.0 * 10.0));
}

TEST_CASE("pi: the first applied() before any poll sets the integrator") {
  auto op = make({{"cv", "T"}, {"sp", 5.0}, {"Kc", -14.02}, {"Ti", "334 s"}});
  op.applied(0, 50.0);
  CHECK(op.block().integrator() == 50.0);
  CHECK(op.block().Ti() == 334.0);
  CHECK(op.block().Tt() == 334.0);
  CHECK(op.block().dt() == 10.0);
  std::vector<double> s{1000.0, 6.0, 0.0, 0.0};
  auto p = op.propose(obs(s));
  CHECK(p.u == -14.02 * (5.0 - 6.0) + 50.0);
  CHECK(p.mode == -1);
  CHECK(p.mode_name == nullptr);
  auto rec = op.record();
  CHECK(rec["e"] == -1.0);
  CHECK(rec["y"] == 6.0);
  CHECK(rec["sp"] == 5.0);
  CHECK(rec["I"] == 50.0);
  CHECK(rec["u_raw"] == p.u);
}

TEST_CASE("pi: the hand-written record is record().dump() byte for byte") {
  auto op = make({{"cv", "T"}, {"sp", "sp_tc_5"}, {"Kc", -14.02}, {"Ti", "334 s"}, {"u_init", 0.0}});
  std::string text;
  op.write_record(text);
  CHECK(text == op.record().dump());  // before the first poll
  const std::vector<double> temperatures{6.0, 5.0, -3.25, 1e-9, 4.999999999999, 1e6, 0.0, -0.0, 12.5};
  for (std::size_t k = 0; k < 60; ++k) {
    std::vector<double> s{1000.0, temperatures[k % temperatures.size()], k % 2 ? 5.0 : 1e-7 * k, 0.0};
    const auto p = op.propose(obs(s));
    op.applied(0, k % 4 ? p.u : 0.0);
    text.clear();
    op.write_record(text);
    INFO("poll " << k << ": " << text);
    CHECK(text == op.record().dump());
  }
}

TEST_CASE("pi: u_init wins over the initial applied MV, and each proposal integrates once") {
  auto op = make({{"cv", "T"}, {"sp", 5.0}, {"Kc", 2.0}, {"Ti", 4}, {"Tt", 8}, {"u_init", 10.0}},
                 1.0);
  op.applied(0, 50.0);
  CHECK(op.block().integrator() == 10.0);
  std::vector<double> s{0.0, 4.0, 0.0, 0.0};
  CHECK(op.propose(obs(s)).u == 12.0);
  op.applied(0, 12.0);
  op.applied(0, 12.0);  // a repeated report: ignored
  CHECK(op.block().integrator() == 10.5);
}

TEST_CASE("pi: setpoint read from a signal at every poll") {
  auto op = make({{"cv", "T"}, {"sp", "sp_tc_5"}, {"Kc", 1.0}, {"Ti", 100}, {"u_init", 0.0}});
  std::vector<double> s{0.0, 10.0, 12.0, 0.0};
  CHECK(op.propose(obs(s)).u == 2.0);
  op.applied(0, 2.0);
  s[2] = 7.0;
  CHECK(op.propose(obs(s)).u == Approx(-3.0 + 10.0 / 100.0 * 2.0));
  CHECK(op.record()["sp"] == 7.0);
  // With no sp, the signal "sp_<agent name>" is the default.
  auto dflt = make({{"cv", "T"}, {"Kc", 1.0}, {"Ti", 100}, {"u_init", 0.0}});
  CHECK(dflt.propose(obs(s)).u == -3.0);
}

TEST_CASE("pi: proportional band gives a mode") {
  auto op = make({{"cv", "T"}, {"sp", 20.0}, {"Kc", -14.02}, {"Ti", 334}, {"pb", 1.0}});
  std::vector<double> s{0.0, 18.0, 0.0, 0.0};
  CHECK(std::string(op.propose(obs(s)).mode_name) == "BELOW");
  s[1] = 20.5;
  CHECK(std::string(op.propose(obs(s)).mode_name) == "IN_BAND");
  s[1] = 21.5;
  auto p = op.propose(obs(s));
  CHECK(std::string(p.mode_name) == "ABOVE");
  CHECK(p.mode == 2);
}

TEST_CASE("pi: parameter errors") {
  const json ok{{"cv", "T"}, {"sp", 5.0}, {"Kc", 1.0}, {"Ti", 334}};
  CHECK(error_key(ok) == "<no error>");
  auto with = [&](const std::string& k, const json& v) {
    json p = ok;
    p[k] = v;
    return p;
  };
  CHECK(error_key(with("cv", "T_in")) == "cv");
  CHECK(error_key(with("sp", "sp_missing")) == "sp");
  CHECK(error_key(with("Ti", 0)) == "Ti");
  CHECK(error_key(with("Ti", -5)) == "Ti");
  CHECK(error_key(with("Ti", "0 s")) == "Ti");
  CHECK(error_key(with("Ti", "soon")) == "Ti");
  CHECK(error_key(with("Tt", -1)) == "Tt");
  CHECK(error_key(with("pb", 0)) == "pb");
  json no_ti = ok;
  no_ti.erase("Ti");
  CHECK(error_key(no_ti) == "Ti");
  try {
    make(with("cv", "T_in"));
  } catch (const sdk::ParamError& e) {
    CHECK(std::string(e.what()) == "unknown signal 'T_in'; expected one of C, T, sp_tc_5, u0");
  }
  CHECK_THROWS_AS(make(ok, 0.0), std::invalid_argument);
}

// Defined by ARCMAS_PLUGIN in pi.cpp, which this test compiles in.
extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {
struct Reported {
  std::string key, message;
};
void on_param_error(void* ctx, const char* key, const char* message) {
  *static_cast<Reported*>(ctx) = {key, message};
}
}  // namespace

TEST_CASE("pi: through the C ABI") {
  const arcmas_plugin_descriptor* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_OPERATOR);
  CHECK(std::string(d->name) == "pi");
  CHECK(json::parse(d->param_schema)["additionalProperties"] == false);
  Reported r;
  arcmas_host host{sizeof(arcmas_host), &r, nullptr, &on_param_error, nullptr, nullptr};
  const std::string ctx = context().raw().dump();
  CHECK(d->create(&host, R"({"cv":"T","Kc":1,"Ti":-3})", ctx.c_str()) == nullptr);
  CHECK(r.key == "Ti");

  arcmas_instance h = d->create(&host, R"({"cv":"T","sp":5,"Kc":2,"Ti":4,"Tt":8})", ctx.c_str());
  REQUIRE(h != nullptr);
  auto* vt = static_cast<const arcmas_operator_vtable*>(d->vtable);
  CHECK(vt->applied(h, 0, 10.0) == ARCMAS_OK);
  double s[] = {0.0, 4.0, 0.0, 0.0};
  arcmas_observation o{0, s, 4};
  arcmas_proposal p{};
  CHECK(vt->propose(h, &o, &p) == ARCMAS_OK);
  CHECK(p.u == 12.0);
  CHECK(json::parse(vt->record(h))["u_raw"] == 12.0);
  d->destroy(h);
}
