// The supervisory tier on an assembled run (case_iib with the smart
// orchestrator and the scheduled supervisor): it keeps the measured CVs of
// the last rate_window, ticks at whole multiples of the supervisory period
// from t = 0 with a snapshot of the run, hands the answer's parameters to
// the orchestrator, writes one supervisor.jsonl line per tick, and counts
// its outcomes itself (Tier::counters()).
#include <catch2/catch.hpp>

#include <map>

#include <nlohmann/json.hpp>

#include "sim/supervisor_tier.hpp"
#include "sim/tier_list.hpp"
#include "hand_built.hpp"
#include "tier_fixture.hpp"

using namespace arcmas;
using namespace arcmas::test;

namespace {
constexpr SimTime s(double seconds) { return static_cast<SimTime>(seconds * 1e6); }
}  // namespace

TEST_CASE("supervisor tier: none without a supervisor") {
  AssembledRun run("case_iib", "arc_mas");
  CHECK(make_supervisor_tier(TierSetting{*run.assembly, run.state, nullptr, nullptr}) == nullptr);
}

TEST_CASE("supervisor tier: ticks every period from t = 0, one line each, its outcomes counted by the tier") {
  AssembledRun run("case_iib", "smart_mas_scheduled");
  Assembly& a = *run.assembly;
  KeepingRecorder rec;
  auto tier = make_supervisor_tier(TierSetting{a, run.state, &rec, nullptr});
  REQUIRE(tier != nullptr);
  CHECK(rec.supervisor_begun);  // the tier declares its own log
  const SimTime period = run.config.supervisor->period;
  REQUIRE(period == s(600));

  EventQueue q;
  tier->schedule(q, 0, s(-60), s(1300));
  const std::size_t C = run.signal("C"), T = run.signal("T");
  SimTime t = 0;
  do {
    t = q.next_time();
    // C rises by 30 ppm/min, T stays.
    run.state.signals[C] = 1000.0 + 0.5 * to_seconds(t);
    run.state.signals[T] = 10.0;
    handle_instant(q, *tier);
  } while (q.next_time() < s(1300));
  CHECK(t == s(1298));

  REQUIRE(rec.supervisor_lines.size() == 3);
  std::map<std::string, double> outcomes;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto line = nlohmann::json::parse(rec.supervisor_lines[k]);
    CHECK(line.at("t") == 600.0 * static_cast<double>(k));
    CHECK(line.at("snapshot").at("t_s") == 600.0 * static_cast<double>(k));
    outcomes[line.at("outcome").get<std::string>()] += 1;
  }
  // The rate of the last window: the least-squares slope of C, per minute.
  const auto snap = nlohmann::json::parse(rec.supervisor_lines[2]).at("snapshot");
  CHECK(snap.at("cvs").at("C").at("rate_per_min").get<double>() == Approx(30.0));
  CHECK(snap.at("cvs").at("T").at("rate_per_min").get<double>() == Approx(0.0).margin(1e-12));
  CHECK(snap.at("agents").size() == a.agents.size());

  const auto counted = tier->counters();
  REQUIRE(counted.size() == 4);
  CHECK(counted[0] == TierCounter{"supervisor_ticks", 3.0});
  CHECK(counted[1] == TierCounter{"supervisor_accepted", outcomes["accepted"]});
  CHECK(counted[2] == TierCounter{"supervisor_rejected", outcomes["rejected"]});
  CHECK(counted[3] == TierCounter{"supervisor_fallthroughs", outcomes["kept"]});
  CHECK(outcomes["accepted"] >= 1);  // the scheduled supervisor answers its table's parameters
  // What the last line says is in force is what the orchestrator holds.
  nlohmann::json in_force = nlohmann::json::object();
  const nlohmann::json tunables = a.arbiter->tunables();  // held: a range over a temporary's member dangles
  for (const auto& p : tunables.at("tunables")) in_force[p.at("name").get<std::string>()] = p.at("value");
  CHECK(nlohmann::json::parse(rec.supervisor_lines[2]).at("parameters") == in_force);
}

// The same tier on parts built by hand (tests/support/hand_built.hpp): a
// supervisor that answers from a script, an orchestrator with one tunable
// (an offset in [-10, 10]), three agents, and no scenario.
namespace {

struct HandBuiltSupervision {
  explicit HandBuiltSupervision(Recorder* rec)
      : doc(params_document(
            "a: {params: {}}\nb: {params: {}}\nc: {params: {}}\n"
            "script:\n  params:\n    answers:\n"
            "      - '{\"regime\": \"warm\", \"parameters\": {\"offset\": 5}, \"rationale\": \"C rises\"}'\n"
            "      - '{\"keep\": true, \"reason\": \"steady\"}'\n"
            "      - '{\"regime\": \"hot\", \"parameters\": {\"offset\": 50}, \"rationale\": \"too far\"}'\n"
            "      - 'not JSON at all'\n")) {
    agents.push_back(linear_agent(doc, "a", 0, "u1"));
    agents.push_back(linear_agent(doc, "b", 1, "u2"));
    agents.push_back(linear_agent(doc, "c", 1, "u2"));
    agents[0].cv = "C";
    agents[0].selector = "min";
    agents[0].priority = 0;
    arbiter = std::make_unique<ArbiterInstance>(
        in_memory_plugin<LowestOrchestrator>("lowest"), doc, "/lowest/params", arbiter_context("lowest"));
    supervisor = std::make_unique<SupervisorInstance>(in_memory_plugin<ScriptedSupervisor>("scripted"), doc,
                                                      "/script/params", supervisor_context("scripted", *arbiter));
    SupervisorParts in;
    in.sample_period = s(2);
    in.period = s(60);
    in.rate_window = s(20);
    in.supervisor = supervisor.get();
    in.arbiter = arbiter.get();
    in.cvs = {"C", "T"};
    in.cv_units = {"ppm", "degC"};
    in.mvs = {"u1", "u2"};
    in.elements = {"a", "b", "c"};
    in.places = {{{0, "min"}, {}, {}}, {{}, {1, "max"}, {0, "min"}}};
    in.agents = &agents;
    state.signals = {1000.0, 10.0};
    state.proposals = {30.0, 60.0, 40.0};
    state.modes = {-1, 2, -1};
    state.mode_names = {"", "", "HOLD"};
    state.proposed = {1, 1, 0};
    state.mv = {30.0, 40.0};
    state.winners = {0, 2};
    tier = std::make_unique<SupervisorTier>(std::move(in), state, rec);
    ScriptedSupervisor::seen().clear();
  }
  Document doc;
  std::vector<AgentSlot> agents;
  std::unique_ptr<ArbiterInstance> arbiter;
  std::unique_ptr<SupervisorInstance> supervisor;
  RunState state;
  std::unique_ptr<SupervisorTier> tier;
};

}  // namespace

TEST_CASE("supervisor tier, hand-built: a tick per period from t = 0, accepted, kept and rejected answers counted") {
  KeepingRecorder rec;
  HandBuiltSupervision x(&rec);
  CHECK(rec.supervisor_begun);
  CHECK_FALSE(x.tier->may_block());  // no router
  EventQueue q;
  x.tier->schedule(q, 0, s(-10), s(190));
  while (!q.empty() && q.next_time() < s(190)) {
    const SimTime t = q.next_time();
    x.state.signals[0] = 1000.0 + 0.5 * to_seconds(t);  // C: +30 ppm/min
    x.state.winners[1] = (t / s(2)) % 2 == 0 ? 2 : 1;   // u2 switches every sample
    handle_instant(q, *x.tier);
  }
  REQUIRE(rec.supervisor_lines.size() == 4);
  std::vector<std::string> outcomes;
  for (const auto& l : rec.supervisor_lines) outcomes.push_back(nlohmann::json::parse(l).at("outcome"));
  CHECK(outcomes == std::vector<std::string>{"accepted", "kept", "rejected", "rejected"});
  CHECK(x.tier->counters() == std::vector<TierCounter>{{"supervisor_ticks", 4.0},
                                                       {"supervisor_accepted", 1.0},
                                                       {"supervisor_rejected", 2.0},
                                                       {"supervisor_fallthroughs", 1.0}});
  // The orchestrator refused 50: the offset of the accepted answer stays,
  // and so does its regime.
  CHECK(x.arbiter->tunables().at("tunables").at(0).at("value") == 5.0);
  const auto last = nlohmann::json::parse(rec.supervisor_lines[3]);
  CHECK(last.at("parameters") == nlohmann::json{{"offset", 5.0}});
  CHECK(last.at("regime") == "warm");
  CHECK(nlohmann::json::parse(rec.supervisor_lines[2]).at("reason").get<std::string>().find("[-10, 10]") !=
        std::string::npos);
}

TEST_CASE("supervisor tier, hand-built: the snapshot holds what the parts and the state say") {
  HandBuiltSupervision x(nullptr);
  EventQueue q;
  x.tier->schedule(q, 0, s(-30), s(70));
  while (!q.empty() && q.next_time() < s(70)) {
    const SimTime t = q.next_time();
    x.state.signals[0] = 1000.0 + 0.5 * to_seconds(t);
    x.state.winners[1] = (t / s(2)) % 2 == 0 ? 2 : 1;
    handle_instant(q, *x.tier);
  }
  REQUIRE(ScriptedSupervisor::seen().size() == 2);  // 0 and 60 s
  const auto snap = ScriptedSupervisor::seen()[1];
  CHECK(snap.at("t_s") == 60.0);
  CHECK(snap.at("rate_window_s") == 20.0);
  CHECK(snap.at("cvs").at("C").at("unit") == "ppm");
  CHECK(snap.at("cvs").at("C").at("rate_per_min").get<double>() == Approx(30.0));
  CHECK(snap.at("cvs").at("T").at("rate_per_min").get<double>() == Approx(0.0).margin(1e-12));
  // At 60 s u2's winner is c (stage 0, min); over the 10 samples of the
  // window (42 ... 60 s) it changed at each: 9 switches.
  const auto& u2 = snap.at("mvs").at("u2");
  CHECK(u2.at("winner") == "c");
  CHECK(u2.at("stage") == 0);
  CHECK(u2.at("selector") == "min");
  CHECK(u2.at("winner_switches") == 9);
  CHECK(snap.at("mvs").at("u1").at("winner_switches") == 0);
  CHECK(snap.at("tunables") == nlohmann::json{{"offset", 5.0}});  // the first answer's
  CHECK(snap.at("regime") == "warm");
  const auto& agents = snap.at("agents");
  REQUIRE(agents.size() == 3);
  CHECK(agents[0] == nlohmann::json{{"name", "a"}, {"cv", "C"}, {"mv", "u1"}, {"proposal", 30.0},
                                    {"mode", nullptr}, {"selector", "min"}, {"priority", 0}});
  CHECK(agents[1].at("mode") == 2);
  CHECK(agents[2].at("proposal").is_null());  // c has not proposed yet
  CHECK(agents[2].at("mode").is_null());
}
