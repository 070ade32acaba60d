// End-to-end: Lever C (hysteresis, continuous target) through the real CLI
// on the shipped Case IIB scenario and the Lever C architecture files. B
// uses the emulated stand-in, as its files say.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
using nlohmann::json;

namespace {

CommandResult run(const std::filesystem::path& scenario_file, const std::filesystem::path& arch_file,
                  const std::filesystem::path& out, const std::string& extra = "") {
  return run_cli(fmt::format("run {} {} --out {} -q {}", scenario_file.string(), arch_file.string(), out.string(),
                             extra));
}

std::filesystem::path run_ok(const std::filesystem::path& out, const std::string& arch, const std::string& extra = "") {
  auto r = run(scenario("case_iib"), scenario(arch), out, extra);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

std::vector<json> jsonl(const std::filesystem::path& p) {
  std::vector<json> out;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

/** @p arch's text with @p from replaced, written beside a link to the
 *  scenario's prompts (the file names its templates relative to itself),
 *  and run on Case IIB. */
CommandResult run_edited(const TempDir& tmp, const std::string& arch, const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::create_directory_symlink(scenario("case_iib").parent_path() / "prompts", tmp.path() / "prompts", ec);
  const auto a = tmp.path() / "arch.yaml";
  write_file(a, replace(read_file(scenario(arch)), from, to));
  return run(scenario("case_iib"), a, tmp.path() / "run");
}

void require_one_located_line(const CommandResult& r, const TempDir& tmp, const std::string& where,
                              const std::string& what) {
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(where));
  CHECK_THAT(r.output, Catch::Contains(what));
  // One error line (an LLM architecture's run also warns, once, that its
  // backend is the emulated stand-in).
  int errors = 0;
  std::istringstream lines(r.output);
  for (std::string l; std::getline(lines, l);) errors += l.rfind("error: ", 0) == 0;
  CHECK(errors == 1);
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "run"));
}

}  // namespace

TEST_CASE("a bad Lever C parameter is one located line and exit 2") {
  {
    // Past the agent's band (tc_5: pb 1 K), which the schema cannot know.
    TempDir tmp("leverc-bad-llm");
    auto r = run_edited(tmp, "llm_mas_b_hyst", "rate_max: 10, hysteresis: 0.25, unit: degC",
                        "rate_max: 10, hysteresis: 5, unit: degC");
    require_one_located_line(r, tmp, "arch.yaml:30:124: agents[0].params.hysteresis", "must be within 0..pb (pb = 1), got 5");
  }
  {
    TempDir tmp("leverc-bad-rule");
    auto r = run_edited(tmp, "rule_mas_hyst", "rate_max: 10, hysteresis: 25, unit: ppm",
                        "rate_max: 10, hysteresis: -25, unit: ppm");
    require_one_located_line(r, tmp, "arch.yaml:20:", "agents[1].params.hysteresis");
  }
  {
    TempDir tmp("leverc-bad-target");
    auto r = run_edited(tmp, "llm_mas_b_target", "rate_max: 10, continuous_target: true, unit: ppm",
                        "rate_max: 10, continuous_target: 1, unit: ppm");
    require_one_located_line(r, tmp, "arch.yaml:35:124: agents[1].params.continuous_target", "expected boolean, got 1");
  }
  {
    // The rule operator has no continuous target: its law is continuous already.
    TempDir tmp("leverc-rule-target");
    auto r = run_edited(tmp, "rule_mas_hyst", "rate_max: 10, hysteresis: 25, unit: ppm",
                        "rate_max: 10, continuous_target: true, unit: ppm");
    require_one_located_line(r, tmp, "arch.yaml:20:", "unknown key 'continuous_target'");
  }
}

TEST_CASE("Lever C set off explicitly gives the default run byte for byte") {
  TempDir tmp("leverc-off");
  const auto plain = run_ok(tmp.path() / "plain", "llm_mas_b");
  const auto off = run_ok(tmp.path() / "off", "llm_mas_b",
                          "--set agents.*.params.hysteresis=0 --set agents.*.params.continuous_target=false");
  for (const char* f : {"trajectory.csv", "metrics.json", "orchestrator.jsonl", "agents/tc_5.jsonl",
                        "agents/cc_1000.jsonl", "agents/tc_heater.jsonl"}) {
    INFO(f);
    CHECK(read_file(plain / f) == read_file(off / f));
  }
  const auto rule_plain = run_ok(tmp.path() / "rule_plain", "rule_mas");
  const auto rule_off = run_ok(tmp.path() / "rule_off", "rule_mas", "--set agents.*.params.hysteresis=0");
  for (const char* f : {"trajectory.csv", "metrics.json", "agents/tc_5.jsonl"}) {
    INFO(f);
    CHECK(read_file(rule_plain / f) == read_file(rule_off / f));
  }
}

TEST_CASE("Rule-MAS with Lever C: the play on v moves the request with the mode, and fewer modes flip") {
  TempDir tmp("leverc-rule");
  const auto off = run_ok(tmp.path() / "off", "rule_mas");
  const auto on = run_ok(tmp.path() / "on", "rule_mas_hyst");
  // tc_5: T >= 5, pb 1, fan 100 -> 0, play 0.25 K.
  const auto recs = jsonl(on / "agents/tc_5.jsonl");
  REQUIRE(recs.size() > 100);
  int moved_band = 0;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const auto& r = recs[i]["detail"];
    const double v = r["v"], vb = r["v_band"];
    INFO("record " << i << ": " << r.dump());
    CHECK(recs[i]["mode"] == r["mode"]);  // the mode the engine counts is the one the band gave
    CHECK(std::abs(v - vb) <= 0.25 + 1e-12);
    const double alpha = std::clamp(vb + 0.5, 0.0, 1.0);
    CHECK(r["alpha"].get<double>() == Approx(alpha).margin(1e-12));
    CHECK(r["mode"] == (vb < -0.5 ? "IDLE" : vb > 0.5 ? "SATURATED" : "ACTIVE"));
    if (i > 0) {
      const auto& prev = recs[i - 1]["detail"];
      moved_band += vb != prev["v_band"].get<double>();
      // The label never changes alone: a change of mode comes with a change of the request.
      if (r["mode"] != prev["mode"]) CHECK(r["u_rule"] != prev["u_rule"]);
    }
  }
  CHECK(moved_band > 0);
  CHECK(moved_band < static_cast<int>(recs.size()) - 1);  // some polls the play held
  const auto m_off = read_metrics(off), m_on = read_metrics(on);
  INFO("mode flips off " << m_off.at("mode_flips") << ", on " << m_on.at("mode_flips"));
  CHECK(m_on.at("mode_flips") < m_off.at("mode_flips"));
  CHECK_FALSE(jsonl(off / "agents/tc_5.jsonl").front()["detail"].contains("v_band"));
}

TEST_CASE("B with Lever C's hysteresis: a held mode stays in force until v leaves its zone by the margin") {
  TempDir tmp("leverc-b-hyst");
  const auto on = run_ok(tmp.path() / "on", "llm_mas_b_hyst");
  const auto recs = jsonl(on / "agents/tc_5.jsonl");
  REQUIRE(recs.size() > 100);
  auto zone_plus = [](const std::string& mode, double v) {  // v within the mode's zone widened by 0.25
    if (mode == "IDLE") return v <= -0.5 + 0.25;
    if (mode == "SATURATED") return v >= 0.5 - 0.25;
    return v >= -0.5 - 0.25 && v <= 0.5 + 0.25;
  };
  int held = 0;
  for (std::size_t i = 1; i < recs.size(); ++i) {
    const auto& r = recs[i]["detail"];
    INFO("record " << i << ": " << recs[i].dump());
    REQUIRE(r.contains("held"));
    REQUIRE(r.contains("mode_in_force"));
    CHECK(r["mode_in_force"] == recs[i]["mode"]);  // what the engine counts as the agent's mode
    if (r["held"] == true) {
      ++held;
      CHECK(r["mode_in_force"] == recs[i - 1]["detail"]["mode_in_force"]);
      CHECK(r["mode_in_force"] != r["mode"]);
      CHECK(zone_plus(r["mode_in_force"], r["v"]));
    } else if (r["fallback"] == false) {
      CHECK(r["mode_in_force"] == r["mode"]);
    }
  }
  CHECK(held > 0);
}

TEST_CASE("B with Lever C's continuous target: the stand-in's u_target, Lever B's term, the slew") {
  TempDir tmp("leverc-b-target");
  const auto on = run_ok(tmp.path() / "on", "llm_mas_b_target");
  // tc_heater: T >= 4, pb 1, heater 0 -> 100, 60 s polls at 10 %/min: 10 a poll.
  const auto recs = jsonl(on / "agents/tc_heater.jsonl");
  REQUIRE(recs.size() > 100);
  int targets = 0, inside = 0;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const auto& r = recs[i]["detail"];
    INFO("record " << i << ": " << r.dump());
    REQUIRE(r["fallback"] == false);
    REQUIRE(r["u_target"].is_number());
    ++targets;
    const double alpha = std::clamp(r["v"].get<double>() + 0.5, 0.0, 1.0);
    CHECK(r["u_target"].get<double>() == Approx(100.0 * alpha).margin(1e-9));
    inside += alpha > 0.0 && alpha < 1.0;
    double u = std::clamp(r["u_target"].get<double>() + r["u_extra"].get<double>(), 0.0, 100.0);
    if (i > 0) {
      const double prev = recs[i - 1]["detail"]["u_request"];
      u = std::clamp(u, prev - 10.0, prev + 10.0);
    }
    CHECK(r["u_request"].get<double>() == Approx(u).margin(1e-9));
  }
  CHECK(targets == static_cast<int>(recs.size()));
  CHECK(inside > 10);  // the axis between the ends is used, not only u_idle and u_saturate
  // Lever B's term is in play: the integral is nonzero somewhere.
  CHECK(std::any_of(recs.begin(), recs.end(), [](const json& r) { return r["detail"]["u_extra"].get<double>() > 0.0; }));
}
