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
