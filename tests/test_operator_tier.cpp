// The operator tier on an assembled run (case_iib with six PI agents): each
// agent is polled at its own period on the signals of the instant, its
// proposal (and mode) held in the run's state and marked as polled for the
// next arbitration; a non-finite proposal ends the run.
#include <catch2/catch.hpp>

#include <cmath>

#include "base/errors.hpp"
#include "sim/operator_tier.hpp"
#include "sim/sample_tier.hpp"
#include "sim/tier_list.hpp"
#include "hand_built.hpp"
#include "tier_fixture.hpp"

using namespace arcmas;
using namespace arcmas::test;
using Catch::Matchers::Contains;

namespace {

constexpr SimTime s(double seconds) { return static_cast<SimTime>(seconds * 1e6); }

// The run at its start, as Simulation starts it: the agents told the
// initial MVs, the signals of t = 0 measured, then T and C set by hand.
void start(AssembledRun& run, double T, double C) {
  Assembly& a = *run.assembly;
  for (auto& agent : a.agents) agent.instance->applied(0, a.initial_commands[agent.mv]);
  auto sample = make_sample_tier(TierSetting{a, run.state, nullptr, nullptr});
  EventQueue q;
  sample->schedule(q, 0, 0, s(2));
  handle_instant(q, *sample);
  run.state.signals[run.signal("T")] = T;
  run.state.signals[run.signal("C")] = C;
}

}  // namespace

TEST_CASE("operator tier: every agent is polled at its period, in declaration order") {
  AssembledRun run("case_iib", "arc_mas");
  auto tier = make_operator_tier(TierSetting{*run.assembly, run.state, nullptr, nullptr});
  CHECK_FALSE(tier->may_block());  // no LLM backend
  EventQueue q;
  tier->schedule(q, 2, 0, s(10));
  std::vector<int> targets;
  while (q.next_time() == 0) {
    CHECK(q.peek().phase == Phase::kOperator);
    CHECK(q.peek().kind == 2);
    targets.push_back(q.pop().target);
  }
  CHECK(targets == std::vector<int>{0, 1, 2, 3, 4, 5});
  CHECK(q.next_time() == s(2));  // period: sample
}

TEST_CASE("operator tier: a poll holds each agent's PI proposal on the instant's signals") {
  AssembledRun run("case_iib", "arc_mas");
  start(run, 7.0, 1200.0);
  auto tier = make_operator_tier(TierSetting{*run.assembly, run.state, nullptr, nullptr});
  EventQueue q;
  tier->schedule(q, 0, 0, s(10));
  CHECK(handle_instant(q, *tier) == 0);
  const RunState& st = run.state;
  CHECK(st.polled == std::vector<char>(6, 1));
  CHECK(st.proposed == std::vector<char>(6, 1));
  // u = Kc (sp - y) + I, I at the initial MV (u1 = u0 = 50 %, u2 = 0).
  CHECK(st.proposals[run.agent("tc_5")] == Approx(-14.02 * (5.0 - 7.0) + 50.0));
  CHECK(st.proposals[run.agent("cc_1000")] == Approx(-0.173 * (1000.0 - 1200.0) + 50.0));
  const double sp_heater = st.signals[run.signal("sp_tc_heater")];
  CHECK(st.proposals[run.agent("tc_heater")] == Approx(18.08 * (sp_heater - 7.0)));
  CHECK(st.modes[run.agent("tc_5")] == -1);  // a PI without pb reports no mode

  // The next poll, at 2 s, sees the new signals.
  run.state.signals[run.signal("T")] = 6.0;
  run.state.polled.assign(6, 0);
  CHECK(handle_instant(q, *tier) == s(2));
  CHECK(st.polled == std::vector<char>(6, 1));
  // No arbitration in between: the integrator has not moved.
  CHECK(st.proposals[run.agent("tc_5")] == Approx(-14.02 * (5.0 - 6.0) + 50.0));
}

TEST_CASE("operator tier: a non-finite proposal ends the run, naming the agent and the time") {
  AssembledRun run("case_iib", "arc_mas");
  start(run, std::nan(""), 1200.0);
  auto tier = make_operator_tier(TierSetting{*run.assembly, run.state, nullptr, nullptr});
  EventQueue q;
  tier->schedule(q, 0, 0, s(10));
  CHECK_THROWS_WITH(handle_instant(q, *tier), Contains("agent 'tc_5' proposed a non-finite value at t = 0 s"));
}

TEST_CASE("operator tier: only agents whose poll may wait on I/O are polled on worker threads") {
  // Rule agents say they never wait: polled on the simulation thread, no pool.
  AssembledRun rule("case_iib", "rule_mas");
  for (const auto& a : rule.assembly->agents) {
    CHECK(a.concurrent);
    CHECK_FALSE(a.pooled);
  }
  CHECK(rule.assembly->pool == nullptr);
  // LLM agents wait only on their backend: the in-process stand-in never does.
  AssembledRun stand_in("case_iib", "llm_mas_b");
  CHECK_FALSE(stand_in.assembly->router->may_block("operator"));
  for (const auto& a : stand_in.assembly->agents) CHECK_FALSE(a.pooled);
  CHECK(stand_in.assembly->pool == nullptr);
  // A server may keep them waiting: all six on the pool, one thread each.
  AssembledRun server("case_iib", "llm_mas_b",
                      {"llm_backends.operator.plugin=openai_compat",
                       "llm_backends.operator.base_url=http://127.0.0.1:9/v1", "llm_backends.operator.model=m"});
  CHECK(server.assembly->router->may_block("operator"));
  CHECK(server.assembly->router->may_block("no such backend"));
  for (const auto& a : server.assembly->agents) CHECK(a.pooled);
  CHECK(server.assembly->pool != nullptr);
}

// The same tier on agents built by hand (tests/support/hand_built.hpp): no
// scenario and no shipped plugin, only what the tier itself must do.
namespace {

struct HandBuiltOperators {
  explicit HandBuiltOperators(bool concurrent)
      : doc(params_document("a:\n  params: {signal: 0, gain: 2, bias: 1, mode: 3}\n"
                            "b:\n  params: {signal: 1, gain: -1}\n"
                            "c:\n  params: {signal: 1, gain: 10}\n")),
        router(doc, loader, 1) {
    agents.push_back(linear_agent(doc, "a", 0, "u1"));
    agents.push_back(linear_agent(doc, "b", 1, "u2"));
    agents.push_back(linear_agent(doc, "c", 1, "u2"));
    agents[0].config.period = s(2);
    agents[1].config.period = s(6);
    agents[2].config.period = s(6);
    for (auto& a : agents) a.concurrent = a.pooled = concurrent;
    if (concurrent) pool = std::make_unique<WorkerPool>(3);
    state.signals = {4.0, 7.0};
    state.proposals.assign(3, 0.0);
    state.modes.assign(3, -1);
    state.mode_names.assign(3, "");
    state.polled.assign(3, 0);
    state.proposed.assign(3, 0);
    tier = std::make_unique<OperatorTier>(agents, router, pool.get(), state);
    tier->schedule(q, 5, 0, s(20));
  }
  Document doc;
  PluginLoader loader;
  LlmRouter router;
  std::vector<AgentSlot> agents;
  std::unique_ptr<WorkerPool> pool;
  RunState state;
  std::unique_ptr<OperatorTier> tier;
  EventQueue q;
};

}  // namespace

TEST_CASE("operator tier, hand-built: each agent at its own period, its proposal and mode held until its next poll") {
  HandBuiltOperators x(false);
  CHECK_FALSE(x.tier->may_block());  // a router without backends
  std::vector<SimTime> times;
  std::vector<std::vector<char>> polled;
  for (int k = 0; k < 4; ++k) {
    x.state.polled.assign(3, 0);
    x.state.signals = {4.0 + k, 7.0 - k};
    times.push_back(handle_instant(x.q, *x.tier));
    polled.push_back(x.state.polled);
  }
  CHECK(times == std::vector<SimTime>{0, s(2), s(4), s(6)});
  CHECK(polled == std::vector<std::vector<char>>{{1, 1, 1}, {1, 0, 0}, {1, 0, 0}, {1, 1, 1}});
  // At 6 s: a sees 7, b and c see 4; b and c were not polled in between.
  CHECK(x.state.proposals == std::vector<double>{2 * 7.0 + 1, -4.0, 40.0});
  CHECK(x.state.modes == std::vector<int32_t>{3, -1, -1});
  CHECK(x.state.proposed == std::vector<char>{1, 1, 1});
}

TEST_CASE("operator tier, hand-built: concurrent agents due together are polled as one batch on the pool") {
  HandBuiltOperators serial(false), pooled(true);
  // One event handed over: a serial tier polls its agent alone, a
  // concurrent one takes the others due at the instant out of the queue.
  for (HandBuiltOperators* x : {&serial, &pooled}) x->tier->handle(x->q.pop(), x->q);
  CHECK(serial.state.polled == std::vector<char>{1, 0, 0});
  CHECK(pooled.state.polled == std::vector<char>{1, 1, 1});
  CHECK(pooled.q.next_time() == s(2));
  handle_instant(serial.q, *serial.tier);  // the other two
  CHECK(pooled.state.proposals == serial.state.proposals);
  CHECK(pooled.state.proposals == std::vector<double>{9.0, -7.0, 70.0});
}

TEST_CASE("operator tier, hand-built: a proposal that is not finite ends the run, naming the agent and the time") {
  HandBuiltOperators x(false);
  x.state.signals = {4.0};  // b reads signal 1, which is not there: NaN
  CHECK_THROWS_WITH(handle_instant(x.q, *x.tier), Contains("agent 'b' proposed a non-finite value at t = 0 s"));
}
