// The arbitration tier on an assembled run (case_iib, six PI agents and the
// declared selector chain): the held proposals become the applied MVs and
// their winners, the plant gets the new commands (and the integrator a
// restart), and each agent polled since the last arbitration is told the
// value applied to its MV, which its back-calculation integrates.
#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "sim/arbitration_tier.hpp"
#include "sim/operator_tier.hpp"
#include "sim/sample_tier.hpp"
#include "sim/tier_list.hpp"
#include "hand_built.hpp"
#include "tier_fixture.hpp"

using namespace arcmas;
using namespace arcmas::test;

namespace {

constexpr SimTime s(double seconds) { return static_cast<SimTime>(seconds * 1e6); }

struct Arbitrated {
  explicit Arbitrated(double cc_1000, Recorder* rec = nullptr) : run("case_iib", "arc_mas") {
    Assembly& a = *run.assembly;
    for (auto& agent : a.agents) agent.instance->applied(0, a.initial_commands[agent.mv]);
    a.system->set_commands(a.initial_commands);
    history.reserve(a.input_names.size(), 8);
    const TierSetting setting{a, run.state, rec, &history};
    sample = make_sample_tier(setting);
    operators = make_operator_tier(setting);
    arbitration = make_arbitration_tier(setting);
    sample->schedule(sq, 0, 0, s(10));
    operators->schedule(oq, 1, 0, s(10));
    arbitration->schedule(aq, 2, 0, s(10));
    handle_instant(sq, *sample);
    handle_instant(oq, *operators);  // every agent polled at t = 0
    // The chain on u1: u0 -> MIN(tc_5) -> MAX(cc_1000, tc_20) -> MIN(tc_0)
    // -> MAX(cc_3000) -> clip. With the lower defenders idle at 100 and the
    // upper ones at 0, cc_1000's request reaches u1; u2 is tc_heater's.
    auto& p = run.state.proposals;
    p[run.agent("tc_5")] = 100;
    p[run.agent("cc_1000")] = cc_1000;
    p[run.agent("tc_20")] = 0;
    p[run.agent("tc_0")] = 100;
    p[run.agent("cc_3000")] = 0;
    p[run.agent("tc_heater")] = 25;
    reinit_before = run.state.reinit;
    handle_instant(aq, *arbitration);
  }
  AssembledRun run;
  CommandHistory history;
  std::unique_ptr<Tier> sample, operators, arbitration;
  EventQueue sq, oq, aq;
  bool reinit_before{false};
};

}  // namespace

TEST_CASE("arbitration tier: the chain's MVs are applied, with their winners, and the integrator restarts") {
  Arbitrated x(80);
  const RunState& st = x.run.state;
  CHECK_FALSE(x.reinit_before);
  CHECK(st.mv == std::vector<double>{80, 25});
  CHECK(st.winners[0] == x.run.element("cc_1000"));
  CHECK(st.winners[1] == x.run.element("tc_heater"));
  CHECK(x.run.assembly->system->commands() == st.mv);
  CHECK(st.reinit);
  CHECK(st.polled == std::vector<char>(6, 0));  // told, and cleared for the next poll
  CHECK(x.aq.next_time() == s(2));              // period: sample
}

TEST_CASE("arbitration tier: each polled agent integrates the value applied to its MV (back-calculation)") {
  // The same instant twice, with a different value reaching u1; tc_5 then
  // proposes again on the same signals. Its integrator moved by
  // dt (u_applied - u_raw) / Tt (Tt = Ti = 334 s, dt = 2 s) besides its own
  // error term, so the two proposals differ by dt * 20 / Tt.
  Arbitrated at80(80), at60(60);
  for (Arbitrated* x : {&at80, &at60}) {
    x->run.state.polled.assign(6, 0);
    CHECK(handle_instant(x->oq, *x->operators) == s(2));
  }
  const std::size_t tc_5 = at80.run.agent("tc_5");
  const double d = at80.run.state.proposals[tc_5] - at60.run.state.proposals[tc_5];
  CHECK(d == Approx(2.0 * 20.0 / 334.0));
  // The heater's agent saw 25 % applied in both: no difference.
  const std::size_t heater = at80.run.agent("tc_heater");
  CHECK(at80.run.state.proposals[heater] == Approx(at60.run.state.proposals[heater]));
}

TEST_CASE("arbitration tier: it keeps the MV history when asked and logs the agents and the orchestrator") {
  KeepingRecorder rec;
  Arbitrated x(80, &rec);
  REQUIRE(x.history.size() == 1);
  CHECK(x.history.time(0) == 0);
  CHECK(x.history.values(0)[0] == 80.0);
  CHECK(x.history.values(0)[1] == 25.0);
  CHECK(rec.agent_names.size() == 6);
  CHECK(rec.agent_names[0] == "tc_5");
  // At the first arbitration every agent's line is due; only cc_1000 and tc_heater won.
  REQUIRE(rec.agent_lines.size() == 6);
  const auto line = nlohmann::json::parse(rec.agent_lines.at(x.run.agent("cc_1000")).at(0));
  CHECK(line.at("won") == true);
  CHECK(line.at("u") == 80.0);
  CHECK(nlohmann::json::parse(rec.agent_lines.at(x.run.agent("tc_5")).at(0)).at("won") == false);
  REQUIRE(rec.orchestrator_lines.size() == 1);
  const auto orch = nlohmann::json::parse(rec.orchestrator_lines[0]);
  CHECK(orch.at("mv").at("u1") == 80.0);
  CHECK(orch.at("winners").at("u1") == "cc_1000");
  CHECK_FALSE(rec.controller_begun);  // an orchestrator writes no controller lines
}

// The same tier on parts built by hand (tests/support/hand_built.hpp): three
// agents, a on u1 and b, c on u2, and an orchestrator that applies the
// lowest request on each MV. The plant is the hand-built one of the sample
// tier's test.
namespace {

struct HandBuiltArbitration {
  explicit HandBuiltArbitration(Recorder* rec = nullptr, std::vector<MvBounds> bounds = {})
      : doc(params_document("a: {params: {}}\nb: {params: {}}\nc: {params: {}}\n")),
        plant({nlohmann::json(0), nlohmann::json(80), nlohmann::json(0.001), nlohmann::json(300)}) {
    agents.push_back(linear_agent(doc, "a", 0, "u1"));
    agents.push_back(linear_agent(doc, "b", 1, "u2"));
    agents.push_back(linear_agent(doc, "c", 1, "u2"));
    arbiter = std::make_unique<ArbiterInstance>(
        in_memory_plugin<LowestOrchestrator>("lowest"), doc, "/lowest/params", arbiter_context("lowest"));
    ArbitrationParts in;
    in.period = s(4);
    in.log_period = s(60);
    in.arbiter_name = "lowest";
    in.arbiter = arbiter.get();
    in.system = plant.system.get();
    in.agents = &agents;
    in.mvs = {"u1", "u2"};
    in.elements = {"a", "b", "c"};
    in.bounds = std::move(bounds);
    // Each element's request is its agent's proposal.
    const RequestSource agent_a{RequestSource::Kind::agent, 0, 0.0}, agent_b{RequestSource::Kind::agent, 1, 0.0},
        agent_c{RequestSource::Kind::agent, 2, 0.0};
    in.sources = {{agent_a, agent_b, agent_c}, {agent_a, agent_b, agent_c}};
    state.proposals = {30.0, 60.0, 40.0};
    state.modes.assign(3, -1);
    state.mode_names.assign(3, "");
    state.polled = {1, 0, 1};
    state.proposed.assign(3, 1);
    state.mv = {50.0, 0.0};
    state.winners.assign(2, -1);
    state.conditioned.assign(2, -1);
    history.reserve(2, 8);
    tier = std::make_unique<ArbitrationTier>(std::move(in), state, rec, &history);
    tier->schedule(q, 0, 0, s(20));
    LinearOperator::told().clear();
  }
  Document doc;
  HandBuiltPlant plant;
  std::vector<AgentSlot> agents;
  std::unique_ptr<ArbiterInstance> arbiter;
  RunState state;
  CommandHistory history;
  std::unique_ptr<ArbitrationTier> tier;
  EventQueue q;
};

}  // namespace

TEST_CASE("arbitration tier, hand-built: the arbiter's MVs reach the plant, and only the polled agents are told") {
  HandBuiltArbitration x;
  CHECK_FALSE(x.tier->may_block());  // an orchestrator, no router
  CHECK(handle_instant(x.q, *x.tier) == 0);
  CHECK(x.state.mv == std::vector<double>{30.0, 40.0});
  CHECK(x.state.winners == std::vector<int32_t>{0, 2});
  CHECK(x.plant.system->commands() == x.state.mv);
  CHECK(x.state.reinit);
  // a and c were polled since the last arbitration: each learns its MV's value.
  CHECK(LinearOperator::told() == std::vector<std::pair<double, double>>{{0.0, 30.0}, {0.0, 40.0}});
  CHECK(x.state.polled == std::vector<char>{0, 0, 0});
  CHECK(x.history.size() == 1);
  CHECK(x.history.values(0)[1] == 40.0);

  // The same MVs again: the plant's commands stand, so no restart.
  x.state.reinit = false;
  CHECK(handle_instant(x.q, *x.tier) == s(4));
  CHECK_FALSE(x.state.reinit);
  CHECK(LinearOperator::told().size() == 2);  // nobody polled in between
}

TEST_CASE("arbitration tier, hand-built: a non-finite MV ends the run, naming the arbiter, the MV and the time") {
  HandBuiltArbitration x;
  x.state.proposals[1] = std::nan("");  // b comes first on u2, and 40 < NaN is false: b's NaN wins
  CHECK_THROWS_WITH(handle_instant(x.q, *x.tier), Catch::Matchers::Contains("lowest set u2 to a non-finite value at t = 0 s"));
}

TEST_CASE("arbitration tier, hand-built: with a recorder, the agents' and the orchestrator's lines") {
  KeepingRecorder rec;
  HandBuiltArbitration x(&rec);
  CHECK(rec.agent_names == std::vector<std::string>{"a", "b", "c"});
  handle_instant(x.q, *x.tier);
  CHECK(rec.agent_lines.size() == 2);  // a and c, polled; b was not
  CHECK(nlohmann::json::parse(rec.agent_lines.at(2).at(0)).at("won") == true);
  REQUIRE(rec.orchestrator_lines.size() == 1);
  const auto orch = nlohmann::json::parse(rec.orchestrator_lines[0]);
  CHECK(orch.at("winners") == nlohmann::json{{"u1", "a"}, {"u2", "c"}});
  CHECK(orch.at("proposals").at("b") == 60.0);
  // The winners stand and the log period has not passed: no second line.
  handle_instant(x.q, *x.tier);
  CHECK(rec.orchestrator_lines.size() == 1);
}

TEST_CASE("arbitration tier, hand-built: a command outside the plant's range is clipped before the plant, counted") {
  // u1 may move over 0..20 only; a's 30 reaches the arbiter's output. u2
  // declares no range: c's 40 passes as it is, and has no counter.
  std::vector<MvBounds> bounds(2);
  bounds[0].range = std::make_pair(0.0, 20.0);
  KeepingRecorder rec;
  HandBuiltArbitration x(&rec, bounds);
  handle_instant(x.q, *x.tier);
  CHECK(x.state.mv == std::vector<double>{20.0, 40.0});
  CHECK(x.plant.system->commands() == x.state.mv);
  CHECK(x.history.values(0)[0] == 20.0);
  // a's back-calculation is told what the plant got.
  CHECK(LinearOperator::told() == std::vector<std::pair<double, double>>{{0.0, 20.0}, {0.0, 40.0}});
  CHECK(x.state.at_bound == std::vector<char>{1, 0});
  CHECK(x.state.tied == std::vector<int32_t>{kTiedNone, kTiedNone});  // a asked 30: clipped, not tied
  CHECK(nlohmann::json::parse(rec.orchestrator_lines.at(0)).at("mv").at("u1") == 20.0);
  CHECK(x.tier->counters() == std::vector<TierCounter>{{"mv_outside_range_u1", 1.0}});
  handle_instant(x.q, *x.tier);  // still outside: counted again
  x.state.proposals[0] = 10.0;
  handle_instant(x.q, *x.tier);  // back inside
  CHECK(x.state.mv[0] == 10.0);
  CHECK(x.state.at_bound[0] == 0);
  CHECK(x.tier->counters() == std::vector<TierCounter>{{"mv_outside_range_u1", 2.0}});
}

TEST_CASE("arbitration tier, hand-built: a winner whose request equals a bound is tied with it, in both records") {
  // u2's final clip is [40, 90] and its range 0..100: c's 40 equals the clip's bottom.
  std::vector<MvBounds> bounds(2);
  bounds[1].clip = std::make_pair(40.0, 90.0);
  bounds[1].range = std::make_pair(0.0, 100.0);
  KeepingRecorder rec;
  HandBuiltArbitration x(&rec, bounds);
  handle_instant(x.q, *x.tier);
  CHECK(x.state.tied == std::vector<int32_t>{kTiedNone, kTiedClip});
  CHECK(x.state.at_bound == std::vector<char>{0, 1});
  const auto c = nlohmann::json::parse(rec.agent_lines.at(2).at(0));
  CHECK(c.at("won") == true);
  CHECK(c.at("tied_with") == "clip");
  CHECK_FALSE(nlohmann::json::parse(rec.agent_lines.at(0).at(0)).contains("tied_with"));
  auto orch = nlohmann::json::parse(rec.orchestrator_lines.at(0));
  CHECK(orch.at("tied_with") == nlohmann::json{{"u2", "clip"}});
  // c at 0, the range's bottom: tied with the range; the change is a new orchestrator line.
  x.state.proposals[2] = 0.0;
  x.state.polled = {0, 0, 1};
  handle_instant(x.q, *x.tier);
  CHECK(x.state.tied[1] == kTiedRange);
  REQUIRE(rec.orchestrator_lines.size() == 2);
  orch = nlohmann::json::parse(rec.orchestrator_lines.at(1));
  CHECK(orch.at("tied_with") == nlohmann::json{{"u2", "range"}});
  CHECK(nlohmann::json::parse(rec.agent_lines.at(2).at(1)).at("tied_with") == "range");
  // Off every bound: untied, and the orchestrator's line has no tied_with.
  x.state.proposals[2] = 50.0;
  x.state.polled = {0, 0, 1};
  handle_instant(x.q, *x.tier);
  CHECK(x.state.tied[1] == kTiedNone);
  REQUIRE(rec.orchestrator_lines.size() == 3);
  CHECK_FALSE(nlohmann::json::parse(rec.orchestrator_lines.at(2)).contains("tied_with"));
}
