// The chain check's rules on chains written by hand (design/chain_check.hpp):
// the paper's barn chain passes; each mistake is found by its rule, at the
// key it is about, with its severity.
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "design/chain_check.hpp"
#include "design/chain_facts.hpp"

using arcmas::FinalClip;
using namespace arcmas::design;
using Catch::Matchers::Contains;

namespace {

// A rule agent on u1 (0..100 %) with its envelope; no Lever B.
ChainAgent defender(const std::string& name, const std::string& cv, Side side, double idle, double sat,
                    Priority priority, int index, const std::string& mv = "u1") {
  ChainAgent a;
  a.name = name;
  a.mv = mv;
  a.plugin = "rule";
  a.pointer = "/agents/" + std::to_string(index);
  a.cv = cv;
  a.priority = priority;
  a.constraint = side;
  a.u_idle = idle;
  a.u_saturate = sat;
  a.request_range = std::make_pair(std::min(idle, sat), std::max(idle, sat));
  return a;
}

ChainStage stage(int k, const std::string& mv, const std::string& selector, std::vector<std::string> members) {
  ChainStage s;
  s.index = k;
  s.selector = selector;
  s.members = std::move(members);
  s.pointer = "/orchestrator/params/mvs/" + mv + "/" + std::to_string(k);
  return s;
}

ChainStage clip(int k, const std::string& mv, double lo, double hi) {
  ChainStage s = stage(k, mv, "clip", {});
  s.lo = lo;
  s.hi = hi;
  return s;
}

FinalClip within(double lo, double hi, int k) {
  FinalClip c;
  c.verdict = FinalClip::Verdict::within;
  c.clip = std::make_pair(lo, hi);
  c.stage = k;
  return c;
}

// The paper's chain with rule agents (scenarios/cowbarn/rule_mas.yaml):
// u0 -> MIN(tc_5) -> MAX(cc_1000, tc_20) -> MIN(tc_0) -> MAX(cc_3000) -> clip.
ChainFacts barn() {
  ChainFacts f;
  f.arbiter = "selector_chain";
  f.arbiter_pointer = "/orchestrator";
  f.has_network = true;
  f.agents = {defender("tc_5", "T", Side::lower, 100, 0, Priority::comfort, 0),
              defender("cc_1000", "C", Side::upper, 0, 100, Priority::comfort, 1),
              defender("tc_20", "T", Side::upper, 0, 100, Priority::comfort, 2),
              defender("tc_0", "T", Side::lower, 100, 0, Priority::safety, 3),
              defender("cc_3000", "C", Side::upper, 0, 100, Priority::safety, 4),
              defender("tc_heater", "T", Side::lower, 0, 100, Priority::comfort, 5, "u2")};
  ChainMv u1;
  u1.name = "u1";
  u1.unit = "%";
  u1.range = std::make_pair(0.0, 100.0);
  u1.pointer = "/orchestrator/params/mvs/u1";
  u1.stages = {stage(0, "u1", "init", {"u0"}),         stage(1, "u1", "min", {"tc_5"}),
               stage(2, "u1", "max", {"cc_1000", "tc_20"}), stage(3, "u1", "min", {"tc_0"}),
               stage(4, "u1", "max", {"cc_3000"}),     clip(5, "u1", 0, 100)};
  u1.final_clip = within(0, 100, 5);
  ChainMv u2;
  u2.name = "u2";
  u2.unit = "%";
  u2.range = std::make_pair(0.0, 100.0);
  u2.pointer = "/orchestrator/params/mvs/u2";
  u2.stages = {stage(0, "u2", "direct", {"tc_heater"}), clip(1, "u2", 0, 100)};
  u2.final_clip = within(0, 100, 1);
  f.mvs = {u1, u2};
  return f;
}

std::vector<Finding> of_rule(const std::vector<Finding>& all, const std::string& rule, Severity s) {
  std::vector<Finding> out;
  for (const auto& f : all)
    if (f.rule == rule && f.severity == s) out.push_back(f);
  return out;
}

std::size_t count(const std::vector<Finding>& all, Severity s) {
  return static_cast<std::size_t>(
      std::count_if(all.begin(), all.end(), [&](const Finding& f) { return f.severity == s; }));
}

ChainAgent& agent(ChainFacts& f, const std::string& name) {
  for (auto& a : f.agents)
    if (a.name == name) return a;
  FAIL("no agent " << name);
  return f.agents.front();
}

}  // namespace

TEST_CASE("the paper's chain passes every rule, and without a model the model-based rules are noted as not checked", "[design]") {
  const auto findings = check_chain(barn());
  for (const auto& f : findings) INFO(f.rule << ": " << f.message);
  CHECK(count(findings, Severity::error) == 0);
  CHECK(count(findings, Severity::warning) == 0);
  for (const char* rule : {"gain-sign", "mv-moves-cv", "rate-vs-tau"}) {
    const auto notes = of_rule(findings, rule, Severity::note);
    REQUIRE(notes.size() == 1);
    CHECK_THAT(notes[0].message, Contains("needs the linear model: not checked"));
  }
  // Every rule is listed and has its check; three of them need the model.
  std::vector<std::string> ids;
  int model_rules = 0;
  for (const auto& r : chain_rules()) {
    ids.push_back(std::string(r.id));
    CHECK(r.check != nullptr);
    model_rules += r.needs_model;
  }
  CHECK(model_rules == 3);
  CHECK(ids == std::vector<std::string>{"final-clip", "selector-direction", "gain-consistency", "priority-order",
                                        "unreachable", "unused-agent", "gain-sign", "mv-moves-cv", "rate-vs-tau"});
}

TEST_CASE("a chain without a network gets one note and no rule", "[design]") {
  ChainFacts f;
  f.arbiter = "cowbarn_arc";
  f.arbiter_pointer = "/controller";
  f.controller = true;
  const auto findings = check_chain(f);
  REQUIRE(findings.size() == 1);
  CHECK(findings[0].severity == Severity::note);
  CHECK(findings[0].pointer == "/controller");
  CHECK_THAT(findings[0].message, Contains("cowbarn_arc is a controller with no selector network"));
}

TEST_CASE("final-clip: a missing clip is a warning, one outside the range an error", "[design]") {
  ChainFacts f = barn();
  f.mvs[0].final_clip = FinalClip{FinalClip::Verdict::missing, std::nullopt, -1, "the network of MV 'u1' ends with no clip"};
  f.mvs[1].final_clip = FinalClip{FinalClip::Verdict::outside, std::make_pair(0.0, 120.0), 1, "outside"};
  const auto findings = check_chain(f);
  const auto warnings = of_rule(findings, "final-clip", Severity::warning);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].pointer == "/orchestrator/params/mvs/u1");
  const auto errors = of_rule(findings, "final-clip", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u2/1/clip");
}

TEST_CASE("selector-direction: a MIN member pushing up or a MAX member pushing down is an error", "[design]") {
  ChainFacts f = barn();
  f.mvs[0].stages[1].selector = "max";  // tc_5 (pushes down) in a MAX stage
  auto findings = check_chain(f);
  auto errors = of_rule(findings, "selector-direction", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u1/1/max/0");
  CHECK_THAT(errors[0].message, Contains("'tc_5' is in a MAX stage of u1 but asks for less u1"));

  f = barn();
  std::swap(*agent(f, "tc_20").u_idle, *agent(f, "tc_20").u_saturate);  // a MAX member pushing down
  errors = of_rule(check_chain(f), "selector-direction", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u1/2/max/1");

  // A direct agent may push either way; an agent with no envelope is noted.
  f = barn();
  std::swap(*agent(f, "tc_heater").u_idle, *agent(f, "tc_heater").u_saturate);
  agent(f, "tc_0").u_idle.reset();
  agent(f, "tc_0").u_saturate.reset();
  findings = check_chain(f);
  CHECK(of_rule(findings, "selector-direction", Severity::error).empty());
  const auto notes = of_rule(findings, "selector-direction", Severity::note);
  REQUIRE(notes.size() == 1);
  CHECK_THAT(notes[0].message, Contains("'tc_0' describes no u_idle and u_saturate"));
}

TEST_CASE("gain-consistency: agents on one (MV, CV) pair that imply opposite gains", "[design]") {
  ChainFacts f = barn();
  agent(f, "tc_0").constraint = Side::upper;  // now implies dT/du1 > 0, against tc_5 and tc_20
  const auto errors = of_rule(check_chain(f), "gain-consistency", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/agents/3");
  CHECK_THAT(errors[0].message, Contains("'tc_0' takes T to rise as u1 rises") && Contains("'tc_5', 'tc_20'"));
  // Two against two on C: on a tie, the ones that disagree with the first declared.
  f = barn();
  f.agents.push_back(defender("cc_a", "C", Side::lower, 0, 100, Priority::comfort, 6));
  f.agents.push_back(defender("cc_b", "C", Side::lower, 0, 100, Priority::comfort, 7));
  f.mvs[0].stages[4].members = {"cc_3000", "cc_a", "cc_b"};
  const auto tie = of_rule(check_chain(f), "gain-consistency", Severity::error);
  REQUIRE(tie.size() == 2);
  CHECK(tie[0].pointer == "/agents/6");
  CHECK(tie[1].pointer == "/agents/7");
}

TEST_CASE("priority-order: a safety stage before a comfort stage is an error, a shared stage a warning", "[design]") {
  ChainFacts f = barn();
  std::swap(f.mvs[0].stages[1].members, f.mvs[0].stages[3].members);  // tc_0 first, tc_5 after the MAX
  auto findings = check_chain(f);
  auto errors = of_rule(findings, "priority-order", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u1/1/min/0");
  CHECK_THAT(errors[0].message, Contains("'tc_0' (safety, stage 1) comes before 'cc_1000' (comfort, stage 2)") &&
                                    Contains("'tc_5' (comfort, stage 3)"));

  // cc_3000 moved into the comfort MAX stage: no member of a stage outranks another.
  f = barn();
  f.mvs[0].stages[2].members = {"cc_1000", "tc_20", "cc_3000"};
  f.mvs[0].stages.erase(f.mvs[0].stages.begin() + 4);
  findings = check_chain(f);
  CHECK(of_rule(findings, "priority-order", Severity::error).empty());
  const auto warnings = of_rule(findings, "priority-order", Severity::warning);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].pointer == "/orchestrator/params/mvs/u1/2/max/2");
  CHECK_THAT(warnings[0].message, Contains("'cc_3000' (safety) shares stage 2 of u1 with 'cc_1000' (comfort, "
                                           "stage 2), 'tc_20' (comfort, stage 2)"));

  // Comfort before economics: a warning, not an error.
  f = barn();
  agent(f, "cc_1000").priority = Priority::economics;
  agent(f, "tc_20").priority = Priority::economics;
  findings = check_chain(f);
  CHECK(of_rule(findings, "priority-order", Severity::error).empty());
  const auto economics = of_rule(findings, "priority-order", Severity::warning);
  REQUIRE(economics.size() == 1);
  CHECK(economics[0].pointer == "/orchestrator/params/mvs/u1/1/min/0");

  // No priorities at all: a note.
  f = barn();
  for (auto& a : f.agents) a.priority = Priority::none;
  findings = check_chain(f);
  CHECK(of_rule(findings, "priority-order", Severity::note).size() == 1);
}

TEST_CASE("unreachable: elements that can never win their stage or survive the stages after it", "[design]") {
  // A MAX stage asking for 30..100 before a MIN stage asking for 0..20:
  // everything before the MIN stage is cut by it.
  ChainFacts f = barn();
  agent(f, "cc_1000").u_idle = 30;
  agent(f, "cc_1000").request_range = std::make_pair(30.0, 100.0);
  agent(f, "tc_0").u_idle = 20;
  agent(f, "tc_0").request_range = std::make_pair(0.0, 20.0);
  auto errors = of_rule(check_chain(f), "unreachable", Severity::error);
  std::vector<std::string> where;
  for (const auto& e : errors) where.push_back(e.pointer);
  CHECK(where == std::vector<std::string>{"/orchestrator/params/mvs/u1/0/init", "/orchestrator/params/mvs/u1/1/min/0",
                                          "/orchestrator/params/mvs/u1/2/max/0", "/orchestrator/params/mvs/u1/2/max/1"});
  CHECK_THAT(errors[2].message, Contains("'cc_1000' can never reach u1: the MIN stage 3 after it ('tc_0') always "
                                         "asks for at most 20, below the least it can pass on (30)"));

  // Cannot win its own stage: a MAX member whose highest request is at or
  // below what the stages before it always pass on (an init constant 50).
  f = barn();
  f.mvs[0].stages[0].value = 50;
  f.mvs[0].stages[1].members = {"tc_20"};  // keep MIN(tc_5) out of the way
  f.mvs[0].stages[1].selector = "max";
  agent(f, "tc_20").u_idle = 0;
  agent(f, "tc_20").request_range = std::make_pair(0.0, 100.0);
  f.mvs[0].stages[2].members = {"cc_1000"};
  agent(f, "cc_1000").request_range = std::make_pair(0.0, 40.0);
  agent(f, "cc_1000").u_saturate = 40;
  agent(f, "tc_5").request_range = std::make_pair(0.0, 100.0);
  errors = of_rule(check_chain(f), "unreachable", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u1/2/max/0");
  CHECK_THAT(errors[0].message, Contains("can never win its MAX stage") && Contains("never below 50"));

  // A member listed after one that always asks for more, in the same stage.
  f = barn();
  agent(f, "cc_1000").u_idle = 60;
  agent(f, "cc_1000").request_range = std::make_pair(60.0, 100.0);
  agent(f, "tc_20").u_saturate = 50;
  agent(f, "tc_20").request_range = std::make_pair(0.0, 50.0);
  errors = of_rule(check_chain(f), "unreachable", Severity::error);
  bool found = false;
  for (const auto& e : errors)
    if (e.pointer == "/orchestrator/params/mvs/u1/2/max/1") {
      found = true;
      CHECK_THAT(e.message, Contains("'cc_1000', before it in the stage, always asks for at least 60"));
    }
  CHECK(found);

  // A tie keeps the value: a MAX member exactly at the value before it never wins.
  f = barn();
  f.mvs[0].stages[0].value = 40;
  f.mvs[0].stages[1] = stage(1, "u1", "max", {"tc_20"});
  f.mvs[0].stages[2].members = {"cc_1000"};
  agent(f, "tc_20").request_range = std::make_pair(10.0, 40.0);
  errors = of_rule(check_chain(f), "unreachable", Severity::error);
  REQUIRE(!errors.empty());
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u1/1/max/0");
  // One above it can.
  agent(f, "tc_20").request_range = std::make_pair(10.0, 40.5);
  for (const auto& e : of_rule(check_chain(f), "unreachable", Severity::error))
    CHECK(e.pointer != "/orchestrator/params/mvs/u1/1/max/0");

  // After a clip to [60, 100], a MAX member asking for at most 40 never wins;
  // one asking for up to 70 may.
  f = barn();
  f.mvs[0].stages.insert(f.mvs[0].stages.begin() + 1, clip(1, "u1", 60, 100));
  for (std::size_t k = 0; k < f.mvs[0].stages.size(); ++k) {
    f.mvs[0].stages[k].index = static_cast<int>(k);
    f.mvs[0].stages[k].pointer = "/orchestrator/params/mvs/u1/" + std::to_string(k);
  }
  f.mvs[0].stages[2] = stage(2, "u1", "max", {"tc_20"});  // in place of MIN(tc_5)
  f.mvs[0].stages[3].members = {"cc_1000"};
  agent(f, "tc_20").request_range = std::make_pair(0.0, 40.0);
  errors = of_rule(check_chain(f), "unreachable", Severity::error);
  REQUIRE(errors.size() == 1);
  CHECK(errors[0].pointer == "/orchestrator/params/mvs/u1/2/max/0");
  CHECK_THAT(errors[0].message, Contains("never below 60"));
  agent(f, "tc_20").request_range = std::make_pair(0.0, 70.0);
  CHECK(of_rule(check_chain(f), "unreachable", Severity::error).empty());

  // Unbounded requests (a PI agent) are never unreachable on their own account.
  f = barn();
  for (auto& a : f.agents) a.request_range.reset();
  CHECK(of_rule(check_chain(f), "unreachable", Severity::error).empty());
}

TEST_CASE("unused-agent: an agent in no stage of its MV", "[design]") {
  ChainFacts f = barn();
  f.mvs[0].stages[2].members = {"cc_1000"};
  const auto warnings = of_rule(check_chain(f), "unused-agent", Severity::warning);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].pointer == "/agents/2");
  CHECK_THAT(warnings[0].message, Contains("'tc_20' drives u1 but is in no stage"));
}

TEST_CASE("a finding's line is located with the source map", "[design]") {
  arcmas::SourceMap map;
  map.set("/agents/2", {"arch.yaml", 12, 5});
  const Finding f{Severity::warning, "unused-agent", "/agents/2", "unused"};
  CHECK(finding_line(map, f) == "arch.yaml:12:5: warning: unused-agent: unused");
  const Finding unknown{Severity::note, "x", "/nowhere", "m"};
  CHECK(finding_line(arcmas::SourceMap{}, unknown) == "note: x: m");
}
