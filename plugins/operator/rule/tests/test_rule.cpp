#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "arcmas/toolkit/dumped_json.hpp"
#include "rule.hpp"

using arcmas::plugins::RuleOperator;
using nlohmann::json;
namespace sdk = arcmas::sdk;
namespace rule = arcmas::plugins::rule;

namespace {

// Signal order: C, T, sp_tc_5, sp_cc_1000, u0
// u1 runs over 0..100 % unless a test gives another range.
sdk::Context context(const std::string& name = "tc_5", double period_s = 60.0,
                     double initial_u = 50.0, double u_min = 0.0, double u_max = 100.0) {
  json signal_info = json::object();
  for (const char* s : {"C", "T", "sp_tc_5", "sp_cc_1000", "u0"}) signal_info[s] = {{"unit", ""}, {"format", ".2f"}};
  return sdk::Context(json{{"name", name},
                           {"mv", "u1"},
                           {"signals", {"C", "T", "sp_tc_5", "sp_cc_1000", "u0"}},
                           {"signal_info", signal_info},
                           {"mv_info", {{"u1", {{"unit", u_max == 100.0 ? "%" : "kW"}, {"format", ".1f"}, {"min", u_min}, {"max", u_max}}}}},
                           {"period_s", period_s},
                           {"sample_period_s", 2.0},
                           {"initial_u", initial_u},
                           {"seed", 1}});
}

RuleOperator make(const json& params, const std::string& name = "tc_5", double period_s = 60.0,
                  double initial_u = 50.0) {
  sdk::Host host(nullptr);
  return RuleOperator(sdk::Params(params), context(name, period_s, initial_u), host);
}

std::string error_key(const json& params, double period_s = 60.0) {
  try {
    make(params, "tc_5", period_s);
  } catch (const sdk::ParamError& e) {
    return e.key();
  }
  return "<no error>";
}

// A MIN-stage temperature agent (tc_5) and a MAX-stage CO2 agent (cc_1000),
// with a slew limit too wide to matter unless a test sets it.
json tc5(double rate_max = 1e6) {
  return {{"cv", "T"}, {"sp", 5.0}, {"constraint", "lower"}, {"u_idle", 100.0}, {"u_saturate", 0.0}, {"pb", 2.0}, {"rate_max", rate_max}};
}
json cc1000() {
  return {{"cv", "C"}, {"sp", 1000.0}, {"constraint", "upper"}, {"u_idle", 0.0}, {"u_saturate", 100.0}, {"pb", 100.0}, {"rate_max", 1e6}};
}
// A heater-like agent (T >= 4, MV up when violated) with Lever B.
json heater(double Ti = 100.0) {
  return {{"cv", "T"}, {"sp", 4.0}, {"constraint", "lower"}, {"u_idle", 0.0}, {"u_saturate", 100.0}, {"pb", 2.0}, {"rate_max", 1e6}, {"lever_b", true}, {"Ti", Ti}};
}

struct Poll {
  double u;
  std::string mode;
  json rec;
};

Poll poll(RuleOperator& op, double C, double T) {
  std::vector<double> s{C, T, 5.0, 1000.0, 50.0};
  auto p = op.propose(sdk::Observation{0, s.data(), s.size()});
  REQUIRE(p.mode_name != nullptr);
  CHECK(rule::mode_code(p.mode_name) == p.mode);
  return {p.u, p.mode_name, op.record()};
}

}  // namespace

TEST_CASE("rule law: violation, mode and alpha at and around the band edges") {
  using rule::Constraint;
  CHECK(rule::violation(Constraint::lower, 4.0, 5.0) == 1.0);
  CHECK(rule::violation(Constraint::upper, 1100.0, 1000.0) == 100.0);
  // PB = 2: the edges v = -1 and v = +1 are ACTIVE, beyond them not.
  CHECK(rule::mode_of(-1.5, 2.0) == rule::kIdle);
  CHECK(rule::mode_of(-1.0, 2.0) == rule::kActive);
  CHECK(rule::mode_of(0.0, 2.0) == rule::kActive);
  CHECK(rule::mode_of(1.0, 2.0) == rule::kActive);
  CHECK(rule::mode_of(1.0000001, 2.0) == rule::kSaturated);
  CHECK(rule::mode_of(-1.0000001, 2.0) == rule::kIdle);
  CHECK(rule::alpha_of(-3.0, 2.0) == 0.0);
  CHECK(rule::alpha_of(-1.0, 2.0) == 0.0);
  CHECK(rule::alpha_of(-0.5, 2.0) == 0.25);
  CHECK(rule::alpha_of(0.0, 2.0) == 0.5);
  CHECK(rule::alpha_of(1.0, 2.0) == 1.0);
  CHECK(rule::alpha_of(7.0, 2.0) == 1.0);
  CHECK(std::string(rule::mode_name(rule::kSaturated)) == "SATURATED");
  CHECK(rule::mode_name(3) == nullptr);
  CHECK(rule::mode_code("HIGH") == -1);
}

TEST_CASE("rule: lower constraint (tc_5, a MIN-stage fan agent) across the band") {
  auto op = make(tc5());
  // v = 5 - T, PB/2 = 1; u = 100 - 100*alpha.
  auto p = poll(op, 0, 6.5);  // v = -1.5
  CHECK(p.mode == "IDLE");
  CHECK(p.rec["alpha"] == 0.0);
  CHECK(p.u == 100.0);
  p = poll(op, 0, 6.0);  // v = -1: the lower edge is ACTIVE
  CHECK(p.mode == "ACTIVE");
  CHECK(p.rec["alpha"] == 0.0);
  CHECK(p.u == 100.0);
  p = poll(op, 0, 5.5);  // v = -0.5
  CHECK(p.mode == "ACTIVE");
  CHECK(p.rec["alpha"] == 0.25);
  CHECK(p.u == 75.0);
  p = poll(op, 0, 5.0);  // v = 0
  CHECK(p.rec["alpha"] == 0.5);
  CHECK(p.u == 50.0);
  p = poll(op, 0, 4.0);  // v = +1: the upper edge is ACTIVE
  CHECK(p.mode == "ACTIVE");
  CHECK(p.rec["alpha"] == 1.0);
  CHECK(p.u == 0.0);
  p = poll(op, 0, 3.75);  // v = 1.25
  CHECK(p.mode == "SATURATED");
  CHECK(p.u == 0.0);
  CHECK(p.rec["v"] == 1.25);
  CHECK(p.rec["y"] == 3.75);
  CHECK(p.rec["sp"] == 5.0);
}

TEST_CASE("rule: upper constraint (cc_1000, a MAX-stage fan agent) across the band") {
  auto op = make(cc1000(), "cc_1000");
  // v = C - 1000, PB/2 = 50; u = 100*alpha.
  auto p = poll(op, 949.0, 0);
  CHECK(p.mode == "IDLE");
  CHECK(p.u == 0.0);
  p = poll(op, 950.0, 0);
  CHECK(p.mode == "ACTIVE");
  CHECK(p.u == 0.0);
  p = poll(op, 1000.0, 0);
  CHECK(p.u == 50.0);
  p = poll(op, 1025.0, 0);
  CHECK(p.rec["alpha"] == 0.75);
  CHECK(p.u == 75.0);
  p = poll(op, 1050.0, 0);
  CHECK(p.mode == "ACTIVE");
  CHECK(p.u == 100.0);
  p = poll(op, 1051.0, 0);
  CHECK(p.mode == "SATURATED");
  CHECK(p.u == 100.0);
  CHECK(p.rec["mode"] == "SATURATED");
}

TEST_CASE("rule: the slew clamp around the agent's own last proposal") {
  // 10 %/min at a 60 s poll: at most 10 % per poll. Initial MV 50 %. The
  // first request is not slewed: idle, it is u_idle.
  auto op = make(tc5(10.0));
  CHECK(poll(op, 0, 7.0).u == 100.0);
  CHECK(poll(op, 0, 3.0).u == 90.0);    // wants 0
  CHECK(poll(op, 0, 3.0).u == 80.0);    // from its own 90, whatever was applied
  op.applied(0, 20.0);                  // another agent won and the fan went down
  CHECK(poll(op, 0, 3.0).u == 70.0);    // the applied MV does not move the reference
  CHECK(op.law().u_applied() == 20.0);  // it is only tracked (an LLM agent shows it)
  CHECK(poll(op, 0, 7.0).u == 80.0);    // wants 100: one step up from 70
  poll(op, 0, 7.0);
  CHECK(poll(op, 0, 7.0).u == 100.0);  // 90 + 10, never past 100
  CHECK(poll(op, 0, 7.0).u == 100.0);
  // 6 %/min at a 30 s poll: 3 % per poll.
  auto slow = make(tc5(6.0), "tc_5", 30.0);
  CHECK(poll(slow, 0, 7.0).u == 100.0);
  CHECK(poll(slow, 0, 3.0).u == 97.0);
  CHECK(slow.law().max_step() == 3.0);
}

TEST_CASE("rule: an MV over -5..5 kW: requests, clip, slew and Lever B in the MV's own range") {
  // A heat pump that cools at -5 kW and heats at +5 kW; tc_5 idles at
  // +5 and saturates at -5. 10 % of the 10 kW span per minute, 60 s poll:
  // 1 kW per poll. Initial MV 0 kW; the first request (idle) is u_idle, +5 kW.
  json p = tc5(10.0);
  p["u_idle"] = 5.0;
  p["u_saturate"] = -5.0;
  sdk::Host host(nullptr);
  RuleOperator op(sdk::Params(p), context("tc_5", 60.0, 0.0, -5.0, 5.0), host);
  CHECK(op.law().max_step() == Approx(1.0));
  CHECK(poll(op, 0, 7.0).u == Approx(5.0));
  CHECK(poll(op, 0, 3.0).u == Approx(4.0));  // wants -5, one step down
  for (int i = 0; i < 10; ++i) poll(op, 0, 3.0);
  CHECK(poll(op, 0, 3.0).u == Approx(-5.0));  // never below the range
  // Inside the band, T = 5: alpha 0.5, halfway from +5 to -5.
  for (int i = 0; i < 10; ++i) poll(op, 0, 5.0);
  CHECK(poll(op, 0, 5.0).u == Approx(0.0).margin(1e-12));
  // A request outside the range is refused with the range and unit.
  p["u_idle"] = 6.0;
  try {
    RuleOperator bad(sdk::Params(p), context("tc_5", 60.0, 0.0, -5.0, 5.0), host);
    FAIL("accepted");
  } catch (const sdk::ParamError& e) {
    CHECK(e.key() == "u_idle");
    CHECK_THAT(e.what(), Catch::Contains("within the MV's range -5..5 kW, got 6"));
  }
}

TEST_CASE("rule: the Lever-B term is clipped to the width of the MV's range") {
  // dt = 60 s, PB = 2, Ti = 1 s on 0..10: K_i = 10/(2*1) = 5 per degC*s; a
  // violation of 1 degC for one poll asks for 300, clipped to +10.
  json p = heater(1.0);
  p["u_saturate"] = 10.0;
  sdk::Host host(nullptr);
  RuleOperator op(sdk::Params(p), context("tc_heater", 60.0, 0.0, 0.0, 10.0), host);
  const auto r = poll(op, 0, 3.0);
  CHECK(r.rec.at("u_extra").get<double>() == 10.0);
  CHECK(r.u == 10.0);
}

TEST_CASE("rule: the first request is the rule value itself, and then u_prev follows what the agent sent") {
  // 10 %/min at a 60 s poll: 10 % per poll. The MV starts at 50 %.
  auto op = make(tc5(10.0));
  CHECK(op.law().u_prev() == 100.0);  // u_idle before any proposal, not the context's initial_u
  CHECK(op.law().u_applied() == 50.0);
  // Idle at the first poll: u_idle at once, so a MIN-stage guard caps nothing at t = 0.
  CHECK(poll(op, 0, 7.0).u == 100.0);
  auto early = make(tc5(10.0));
  early.applied(0, 20.0);  // a host report before the first poll changes nothing
  CHECK(poll(early, 0, 3.0).u == 0.0);  // SATURATED at t = 0: its banded value at once
  CHECK(early.law().u_prev() == 0.0);
  CHECK(poll(early, 0, 7.0).u == 10.0);  // then slewed: one step up
  CHECK(early.law().u_prev() == 10.0);
  auto active = make(tc5(10.0));
  CHECK(poll(active, 0, 5.5).u == 75.0);  // alpha 0.25
  // A MAX-stage agent idles at the bottom: it props nothing up at t = 0.
  json up = cc1000();
  up["rate_max"] = 10.0;
  auto raiser = make(up, "cc_1000");
  CHECK(poll(raiser, 800.0, 5.0).u == 0.0);
}

TEST_CASE("rule: Lever B integrates, holds at saturation, bleeds to zero and locks there") {
  // dt = 10 s, PB = 2, Ti = 100 s: K_i = 100/(2*100) = 0.5 % per degC*s.
  auto op = make(heater(), "tc_heater", 10.0, 0.0);
  auto p = poll(op, 0, 3.5);  // v = 0.5, alpha 0.75; e_int = 5, u_extra = 2.5
  CHECK(p.rec["e_int"] == 5.0);
  CHECK(p.rec["u_extra"] == 2.5);
  CHECK(p.u == 77.5);
  op.applied(0, 77.5);
  p = poll(op, 0, 3.5);  // e_int = 10, u_extra = 5
  CHECK(p.rec["e_int"] == 10.0);
  CHECK(p.u == 80.0);
  op.applied(0, 80.0);
  p = poll(op, 0, 2.0);  // v = 2, not yet at saturation: e_int = 30, u_extra = 15
  CHECK(p.mode == "SATURATED");
  CHECK(p.rec["e_int"] == 30.0);
  CHECK(p.rec["u_extra"] == 15.0);
  CHECK(p.u == 100.0);
  op.applied(0, 100.0);
  p = poll(op, 0, 2.0);  // unsafe and at u_saturate: held
  CHECK(p.rec["e_int"] == 30.0);
  op.applied(0, 100.0);
  p = poll(op, 0, 3.5);  // still unsafe (v = 0.5) and at u_saturate: held
  CHECK(p.rec["e_int"] == 30.0);
  CHECK(p.u == 90.0);  // 75 + 15
  op.applied(0, 100.0);
  p = poll(op, 0, 5.0);  // v = -1: bleeds even though the MV is at u_saturate
  CHECK(p.rec["e_int"] == 20.0);
  CHECK(p.rec["u_extra"] == 10.0);
  CHECK(p.u == 10.0);  // alpha 0
  op.applied(0, 10.0);
  CHECK(poll(op, 0, 5.0).rec["e_int"] == 10.0);
  op.applied(0, 5.0);
  p = poll(op, 0, 5.0);
  CHECK(p.rec["e_int"] == 0.0);
  CHECK(p.u == 0.0);
  op.applied(0, 0.0);
  p = poll(op, 0, 5.0);  // would be -10: locked at zero
  CHECK(p.rec["e_int"] == 0.0);
  CHECK(p.rec["u_extra"] == 0.0);
  p = poll(op, 0, 6.0);  // far on the safe side: still zero, never negative
  CHECK(p.rec["e_int"] == 0.0);
  p = poll(op, 0, 3.5);  // unsafe again: integrates from zero
  CHECK(p.rec["e_int"] == 5.0);
}

TEST_CASE("rule: Lever B holds only while v > 0 and the proposal sent last poll is at u_saturate") {
  // A heater agent, 10 %/min at a 60 s poll (10 % per poll), from 0 %
  // (its first poll idle, so what it sent is 0 %). Ti = 1e6 s keeps
  // u_extra under 0.2 %, so the slew decides what is sent.
  json params = heater(1e6);
  params["rate_max"] = 10.0;
  auto op = make(params, "tc_heater", 60.0, 0.0);
  REQUIRE(poll(op, 0, 7.0).u == 0.0);  // v = -3: idle, e_int stays 0
  // v = 2: SATURATED, the band asks for 100 % at once, but what is sent
  // walks up 10 % per poll; until it has reached 100 % the integral runs
  // (the band's own request sat at u_saturate all along: that is not it).
  double e = 0.0;
  for (int i = 1; i <= 10; ++i) {
    auto p = poll(op, 0, 2.0);
    e += 60.0 * 2.0;
    INFO("poll " << i);
    CHECK(p.mode == "SATURATED");
    CHECK(p.rec["e_int"] == e);
    CHECK(p.u == 10.0 * i);
    op.applied(0, 0.0);  // it loses the selection throughout: no matter
  }
  CHECK(op.law().u_prev() == 100.0);
  // Sent at u_saturate and still unsafe: held, at any depth of violation.
  CHECK(poll(op, 0, 2.0).rec["e_int"] == e);
  auto p = poll(op, 0, 3.9);  // v = 0.1 (ACTIVE, alpha 0.55): held; sends 90, one step down
  CHECK(p.rec["e_int"] == e);
  CHECK(p.u == 90.0);
  // The last proposal (90) is off u_saturate: it integrates again.
  p = poll(op, 0, 2.0);
  CHECK(p.rec["e_int"] == e + 120.0);
  e += 120.0;
  CHECK(p.u == 100.0);
  // Sent at u_saturate but safe (v = -0.5): it bleeds, never held.
  p = poll(op, 0, 4.5);
  CHECK(p.rec["e_int"] == e - 30.0);
  e -= 30.0;
  CHECK(p.u == 90.0);
  // v = 0 exactly, sent 90: integrates, adding nothing.
  CHECK(poll(op, 0, 4.0).rec["e_int"] == e);
}

TEST_CASE("rule: Lever B on a MIN agent holds at u_saturate = 0 and its term is negative") {
  json params = tc5();
  params["lever_b"] = true;
  params["Ti"] = "100 s";
  auto op = make(params, "tc_5", 10.0, 50.0);
  // K_i = (0 - 100)/(2*100) = -0.5; T = 4: v = 1, e_int = 10, u_extra = -5.
  auto p = poll(op, 0, 4.0);
  CHECK(p.rec["e_int"] == 10.0);
  CHECK(p.rec["u_extra"] == -5.0);
  CHECK(p.u == 0.0);
  op.applied(0, 0.0);
  p = poll(op, 0, 3.0);  // v = 2, and the last proposal sat at u_saturate: held
  CHECK(p.rec["e_int"] == 10.0);
  op.applied(0, 40.0);   // it lost the selection: the applied MV does not matter
  p = poll(op, 0, 3.0);  // its own proposal is still at u_saturate: held
  CHECK(p.rec["e_int"] == 10.0);
  p = poll(op, 0, 4.5);  // v = 0.5, alpha 0.75: proposal 25 - 5 = 20; held once more
  CHECK(p.rec["e_int"] == 10.0);
  p = poll(op, 0, 4.5);  // the last proposal (20) is off u_saturate: integrates
  CHECK(p.rec["e_int"] == 15.0);
  CHECK(p.rec["u_extra"] == -7.5);
}

TEST_CASE("rule: the Lever-B term is clipped to +-100 %") {
  // Ti = 1 s: K_i = +-50, and one poll of v = 1 over 10 s gives +-500.
  auto up = make(heater(1.0), "tc_heater", 10.0, 0.0);
  auto p = poll(up, 0, 3.0);
  CHECK(p.rec["e_int"] == 10.0);
  CHECK(p.rec["u_extra"] == 100.0);
  CHECK(p.u == 100.0);
  json params = tc5();
  params["lever_b"] = true;
  params["Ti"] = 1;
  auto down = make(params, "tc_5", 10.0, 50.0);
  p = poll(down, 0, 4.0);
  CHECK(p.rec["u_extra"] == -100.0);
  CHECK(p.u == 0.0);
  // Without Lever B there is no term at all.
  auto off = make(tc5(), "tc_5", 10.0);
  p = poll(off, 0, 4.0);
  CHECK(p.rec["e_int"] == 0.0);
  CHECK(p.rec["u_extra"] == 0.0);
}

TEST_CASE("rule: record() carries every field, and the setpoint may come from a signal") {
  json params = tc5();
  params.erase("sp");  // default: the signal sp_tc_5 (5.0 in poll())
  auto op = make(params);
  auto p = poll(op, 0, 4.5);
  for (const char* k : {"y", "sp", "v", "mode", "alpha", "u_rule", "e_int", "u_extra"})
    CHECK(p.rec.contains(k));
  CHECK(p.rec.size() == 8);
  CHECK(p.rec["sp"] == 5.0);
  CHECK(p.rec["u_rule"] == p.u);
  CHECK(p.u == 25.0);  // alpha 0.75
  json from_signal = cc1000();
  from_signal["sp"] = "sp_cc_1000";
  auto cc = make(from_signal, "cc_1000");
  CHECK(poll(cc, 1025.0, 0).u == 75.0);
  CHECK(op.describe() == json{{"log", "every_poll"},
                              {"concurrent", true},
                              {"may_block", false},
                              {"cv", "T"},
                              {"constraint", "lower"},
                              {"u_idle", 100.0},
                              {"u_saturate", 0.0},
                              {"request_range", {0.0, 100.0}}});
}

TEST_CASE("rule: describe() gives the range of its requests, which Lever B widens to the MV's end") {
  // A MIN-stage agent that asks for 80 % when idle and 20 % when saturated.
  json params = tc5();
  params["u_idle"] = 80.0;
  params["u_saturate"] = 20.0;
  auto bare = make(params);
  CHECK(bare.describe().at("request_range") == json{20.0, 80.0});
  // The integral term pushes past u_saturate, down to the range's 0.
  params["lever_b"] = true;
  params["Ti"] = 100.0;
  auto with_b = make(params);
  CHECK(with_b.describe().at("request_range") == json{0.0, 80.0});
  CHECK(with_b.describe().at("constraint") == "lower");
  // An upper limit pushed up, with Lever B: up to the range's 100.
  json up = cc1000();
  up["u_idle"] = 30.0;
  up["u_saturate"] = 60.0;
  up["lever_b"] = true;
  up["Ti"] = 100.0;
  auto cc = make(up, "cc_1000");
  CHECK(cc.describe().at("request_range") == json{30.0, 100.0});
  CHECK(cc.describe().at("constraint") == "upper");
}

TEST_CASE("rule: the hand-written record is record().dump() byte for byte") {
  // Whole, fractional, tiny, huge and negative values, every mode, Lever B
  // on and off: the log must not change because no document is built.
  auto with_lever_b = make(heater(37.0), "tc_heater", 10.0, 0.0);
  auto lower = make(tc5(3.0));
  auto upper = make(cc1000(), "cc_1000");
  const std::vector<double> temperatures{3.5, 4.0, 2.0, -7.25, 1e-9, 4.000000000001, 5.5, 1e7, 0.0, -0.0};
  const std::vector<double> concentrations{1000.0, 1049.999, 1e-300, 950.0, 1125.5, 0.1, 3e5};
  std::string text;
  int compared = 0;
  for (std::size_t k = 0; k < 40; ++k) {
    const double T = temperatures[k % temperatures.size()] + 0.001 * static_cast<double>(k);
    const double C = concentrations[k % concentrations.size()];
    for (RuleOperator* op : {&with_lever_b, &lower, &upper}) {
      const Poll p = poll(*op, C, T);
      text.clear();
      op->write_record(text);
      INFO("poll " << k << ": " << text);
      CHECK(text == p.rec.dump());
      CHECK(json::parse(text) == p.rec);
      op->applied(0, k % 3 ? p.u : 100.0);
      ++compared;
    }
  }
  CHECK(compared == 120);
  // The SDK's number writer against dump() on values chosen to hit every
  // layout dump() uses (fixed, exponent, whole numbers with ".0").
  for (double v : {0.0, -0.0, 1.0, -1.0, 0.1, 1e-5, 1.5e-7, 123456789012345.0, 1e15, 1e16, 1e17, 2.5e300,
                   5e-324, 0.30000000000000004, 1.0 / 3.0, -2.0 / 7.0}) {
    text.clear();
    sdk::append_dumped_number(text, v);
    CHECK(text == json(v).dump());
  }
  text.clear();
  sdk::append_dumped_number(text, std::nan(""));
  CHECK(text == "null");
}

TEST_CASE("rule: parameter errors") {
  const json ok = tc5();
  CHECK(error_key(ok) == "<no error>");
  auto with = [&](const std::string& k, const json& v) {
    json p = ok;
    p[k] = v;
    return p;
  };
  auto without = [&](const std::string& k) {
    json p = ok;
    p.erase(k);
    return p;
  };
  CHECK(error_key(with("cv", "T_in")) == "cv");
  CHECK(error_key(with("sp", "sp_missing")) == "sp");
  CHECK(error_key(with("constraint", "above")) == "constraint");
  CHECK(error_key(without("constraint")) == "constraint");
  CHECK(error_key(with("u_idle", 120)) == "u_idle");
  CHECK(error_key(with("u_saturate", -1)) == "u_saturate");
  CHECK(error_key(with("u_saturate", 100)) == "u_saturate");  // equal to u_idle
  CHECK(error_key(with("pb", 0)) == "pb");
  CHECK(error_key(without("pb")) == "pb");
  CHECK(error_key(with("rate_max", 0)) == "rate_max");
  CHECK(error_key(with("lever_b", true)) == "Ti");  // Ti is required then
  CHECK(error_key(with("lever_b", "yes")) == "lever_b");
  json b = with("lever_b", true);
  b["Ti"] = "0 s";
  CHECK(error_key(b) == "Ti");
  b["Ti"] = "30 min";
  CHECK(error_key(b) == "<no error>");
  CHECK_THROWS_AS(make(ok, "tc_5", 0.0), std::invalid_argument);
  // Lever C: the play's width lies in 0..pb (pb = 2 here).
  CHECK(error_key(with("hysteresis", -0.1)) == "hysteresis");
  CHECK(error_key(with("hysteresis", 2.5)) == "hysteresis");
  CHECK(error_key(with("hysteresis", "wide")) == "hysteresis");
  CHECK(error_key(with("hysteresis", 2.0)) == "<no error>");
  CHECK(error_key(with("hysteresis", 0)) == "<no error>");
  // The band's place: a fraction of it, 0..1 at both ends included.
  CHECK(error_key(with("band_offset", -0.01)) == "band_offset");
  CHECK(error_key(with("band_offset", 1.01)) == "band_offset");
  CHECK(error_key(with("band_offset", "low")) == "band_offset");
  CHECK(error_key(with("band_offset", 0)) == "<no error>");
  CHECK(error_key(with("band_offset", 1)) == "<no error>");
}

TEST_CASE("rule: band_offset places the band: all on the unsafe side at 0, all on the safe side at 1") {
  auto offset = [](json p, double f) {
    p["band_offset"] = f;
    return p;
  };
  // tc_5 with pb = 2, v = 5 - T, u = 100 - 100*alpha.
  SECTION("0: u_idle at the setpoint, the full request a band past it (droop)") {
    auto op = make(offset(tc5(), 0.0));
    auto p = poll(op, 0, 5.1);  // v = -0.1: below the band
    CHECK(p.mode == "IDLE");
    CHECK(p.u == 100.0);
    CHECK(p.rec["v"] == Approx(-0.1));
    CHECK(p.rec["v_band"] == Approx(-1.1));  // v - pb/2
    p = poll(op, 0, 5.0);  // v = 0: the band's lower edge
    CHECK(p.mode == "ACTIVE");
    CHECK(p.rec["alpha"] == 0.0);
    CHECK(p.u == 100.0);
    p = poll(op, 0, 4.0);  // v = 1: half way
    CHECK(p.rec["alpha"] == 0.5);
    CHECK(p.u == 50.0);
    p = poll(op, 0, 3.0);  // v = 2: the upper edge
    CHECK(p.mode == "ACTIVE");
    CHECK(p.u == 0.0);
    p = poll(op, 0, 2.9);
    CHECK(p.mode == "SATURATED");
    CHECK(p.u == 0.0);
  }
  SECTION("1: u_saturate at the setpoint, u_idle a band before it") {
    auto op = make(offset(tc5(), 1.0));
    auto p = poll(op, 0, 7.1);  // v = -2.1
    CHECK(p.mode == "IDLE");
    CHECK(p.u == 100.0);
    p = poll(op, 0, 7.0);  // v = -2: the lower edge
    CHECK(p.mode == "ACTIVE");
    CHECK(p.u == 100.0);
    p = poll(op, 0, 6.0);  // v = -1
    CHECK(p.u == 50.0);
    CHECK(p.rec["v_band"] == 0.0);  // v + pb/2: the centre of the centred band
    p = poll(op, 0, 5.0);  // v = 0: the upper edge
    CHECK(p.mode == "ACTIVE");
    CHECK(p.u == 0.0);
    p = poll(op, 0, 4.9);
    CHECK(p.mode == "SATURATED");
  }
  SECTION("an upper constraint moves the same way: cc_1000 at 0 asks nothing at 1000 ppm") {
    auto op = make(offset(cc1000(), 0.0), "cc_1000");
    CHECK(poll(op, 999.0, 0).mode == "IDLE");
    CHECK(poll(op, 1000.0, 0).u == 0.0);
    CHECK(poll(op, 1050.0, 0).u == 50.0);
    CHECK(poll(op, 1100.0, 0).u == 100.0);
    CHECK(poll(op, 1100.5, 0).mode == "SATURATED");
    auto safe = make(offset(cc1000(), 1.0), "cc_1000");
    CHECK(poll(safe, 899.0, 0).mode == "IDLE");
    CHECK(poll(safe, 950.0, 0).u == 50.0);
    CHECK(poll(safe, 1000.0, 0).u == 100.0);
  }
  SECTION("0.5 is the centred band, and its records are the default's byte for byte") {
    auto plain = make(tc5(3.0));
    auto centred = make(offset(tc5(3.0), 0.5));
    for (double T : {6.5, 5.0, 4.3, 3.0, 5.9, 4.0000001, 5.5}) {
      const Poll a = poll(plain, 0, T), b = poll(centred, 0, T);
      CHECK(a.u == b.u);
      CHECK(a.mode == b.mode);
      CHECK(a.rec.dump() == b.rec.dump());
      CHECK_FALSE(b.rec.contains("v_band"));
    }
  }
  SECTION("with Lever C the play acts on the moved v, and the hand-written record agrees") {
    json p = offset(tc5(), 0.0);
    p["hysteresis"] = 0.5;
    auto op = make(p);
    CHECK(poll(op, 0, 4.0).rec["v_band"] == 0.0);     // v = 1, moved by -1
    CHECK(poll(op, 0, 3.7).rec["v_band"] == 0.0);     // moved v 0.3: within the play
    const Poll q = poll(op, 0, 3.2);                  // moved v 0.8: the play follows to 0.3
    CHECK(q.rec["v_band"] == Approx(0.3));
    CHECK(q.u == Approx(35.0));  // alpha 0.65
    std::string text;
    op.write_record(text);
    CHECK(text == q.rec.dump());
  }
}

TEST_CASE("rule: Lever C's hysteresis is a play on v that moves request and mode together") {
  // tc_5 with pb = 2: v = 5 - T, zones IDLE v < -1, ACTIVE, SATURATED v > 1.
  // A measurement that wanders by 0.2 K about the SATURATED edge (T = 4):
  // without the play the mode flips at every poll and the request moves
  // with it; with a play of 0.5 K neither moves until T has risen by more
  // than 0.5 K from where the play last stopped.
  const std::vector<double> crossing{3.5, 3.9, 4.1, 3.9, 4.1, 3.9, 4.1, 4.6, 4.6, 5.2, 5.6, 5.2, 4.4};
  json with_play = tc5();
  with_play["hysteresis"] = 0.5;
  auto plain = make(tc5());
  auto played = make(with_play);
  std::vector<Poll> a, b;
  for (double T : crossing) {
    a.push_back(poll(plain, 1000.0, T));
    b.push_back(poll(played, 1000.0, T));
  }
  auto flips = [](const std::vector<Poll>& ps) {
    int n = 0;
    for (std::size_t i = 1; i < ps.size(); ++i) n += ps[i].mode != ps[i - 1].mode;
    return n;
  };
  auto moves = [](const std::vector<Poll>& ps) {
    int n = 0;
    for (std::size_t i = 1; i < ps.size(); ++i) n += ps[i].u != ps[i - 1].u;
    return n;
  };
  // Without the play: SATURATED at 3.5 and 3.9, ACTIVE at 4.1, and so on.
  CHECK(a[2].mode == "ACTIVE");
  CHECK(a[2].u == Approx(5.0));  // v = 0.9: alpha 0.95
  CHECK(flips(a) == 5);
  // With it: v_band starts at v = 1.5 and moves only when v is more than
  // 0.5 from it: T = 4.1 (v = 0.9) pulls it to 1.4, and the wander between
  // 3.9 and 4.1 (v 0.9..1.1) then stays within 0.5 of 1.4.
  CHECK(b[0].rec["v_band"] == 1.5);
  CHECK(b[1].rec["v_band"] == Approx(1.5));  // |1.1 - 1.5| < 0.5: no move
  for (std::size_t i = 0; i < 7; ++i) {
    INFO("poll " << i << " at T = " << crossing[i]);
    CHECK(b[i].mode == "SATURATED");
    CHECK(b[i].u == 0.0);
  }
  // T = 4.6 (v = 0.4): 1.0 below v_band = 1.4, which follows to 0.9:
  // ACTIVE at alpha 0.95, the request and the label at the same poll.
  CHECK(b[7].rec["v_band"] == Approx(0.9));
  CHECK(b[7].mode == "ACTIVE");
  CHECK(b[7].u == Approx(5.0));
  CHECK(b[8].u == b[7].u);
  // Up to T = 5.6 (v = -0.6, v_band -0.1) and back to 4.4 (v = 0.6): the
  // play turns, v_band stays at 0.1 (0.6 - 0.5).
  CHECK(b[10].rec["v_band"] == Approx(-0.1));
  CHECK(b[11].rec["v_band"] == Approx(-0.1));  // 5.2: v = -0.2, within 0.5
  CHECK(b[12].rec["v_band"] == Approx(0.1));
  CHECK(b[12].u == Approx(45.0));  // alpha 0.55
  CHECK(flips(b) == 1);
  CHECK(moves(b) < moves(a));
  // The label never changes without the request: every mode change of
  // the played agent comes with a change of u.
  for (std::size_t i = 1; i < b.size(); ++i)
    if (b[i].mode != b[i - 1].mode) CHECK(b[i].u != b[i - 1].u);
  // Off, the record has no v_band.
  CHECK_FALSE(a[0].rec.contains("v_band"));

  // Lever B integrates v itself, not the played value: a heater agent
  // (T >= 4, pb 2, dt 10 s) at T = 3.8 then 3.9 (v = 0.2, 0.1; v_band 0.2
  // both times) has e_int = 2 + 1.
  json h = heater(37.0);
  h["hysteresis"] = 0.3;
  auto memory = make(h, "tc_heater", 10.0, 0.0);
  poll(memory, 1000.0, 3.8);
  const Poll q = poll(memory, 1000.0, 3.9);
  CHECK(q.rec["v_band"] == Approx(0.2));
  CHECK(q.rec["e_int"] == Approx(3.0));
}

TEST_CASE("rule: with Lever C on, the hand-written record is record().dump() too") {
  json p = heater(37.0);
  p["hysteresis"] = 0.3;
  auto op = make(p, "tc_heater", 10.0, 0.0);
  std::string text;
  for (double T : {3.0, 3.2, 2.9, 4.5, 4.4, 5.0, 3.9}) {
    const Poll q = poll(op, 1000.0, T);
    REQUIRE(q.rec.contains("v_band"));
    text.clear();
    op.write_record(text);
    CHECK(text == q.rec.dump());
  }
}

// Defined by ARCMAS_PLUGIN in rule.cpp, which this test compiles in.
extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {
struct Reported {
  std::string key, message;
};
void on_param_error(void* ctx, const char* key, const char* message) {
  *static_cast<Reported*>(ctx) = {key, message};
}
}  // namespace

TEST_CASE("rule: through the C ABI") {
  const arcmas_plugin_descriptor* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_OPERATOR);
  CHECK(std::string(d->name) == "rule");
  const json schema = json::parse(d->param_schema);
  CHECK(schema["additionalProperties"] == false);
  CHECK(schema["properties"].contains("lever_b"));
  Reported r;
  arcmas_host host{sizeof(arcmas_host), &r, nullptr, &on_param_error, nullptr, nullptr};
  const std::string ctx = context().raw().dump();
  CHECK(d->create(&host, R"({"cv":"T","constraint":"lower","u_idle":100,"u_saturate":0,"pb":-2})",
                  ctx.c_str()) == nullptr);
  CHECK(r.key == "pb");
  arcmas_instance h = d->create(
      &host, R"({"cv":"T","sp":5,"constraint":"lower","u_idle":100,"u_saturate":0,"pb":2})",
      ctx.c_str());
  REQUIRE(h != nullptr);
  auto* vt = static_cast<const arcmas_operator_vtable*>(d->vtable);
  CHECK(json::parse(vt->describe(h))["concurrent"] == true);
  CHECK(vt->applied(h, 0, 50.0) == ARCMAS_OK);
  double s[] = {0.0, 5.0, 5.0, 1000.0, 50.0};
  arcmas_observation o{0, s, 5};
  arcmas_proposal p{};
  CHECK(vt->propose(h, &o, &p) == ARCMAS_OK);
  CHECK(p.u == 50.0);  // alpha 0.5: the first request, not slewed
  CHECK(p.mode == rule::kActive);
  CHECK(std::string(p.mode_name) == "ACTIVE");
  CHECK(json::parse(vt->record(h))["u_rule"] == 50.0);
  d->destroy(h);
}
