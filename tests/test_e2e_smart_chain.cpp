// End-to-end: smart_chain through the real CLI on the cow-barn YAML.
// The zero-knob swap: with dwell 0, every trend gain 0 and no supervisor,
// smart_chain gives the same run directory as selector_chain on the three
// scenarios, for rule_mas and llm_mas_b, both switched by --set to
// smart_mas_rule.yaml's orchestrator with the knobs at 0. Then the knobs on.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <sstream>

#include <fmt/format.h>

#include "config/document.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
using nlohmann::json;

namespace {

std::vector<json> lines_of(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

std::filesystem::path run_ok(const TempDir& tmp, const std::string& name, const std::string& scenario_name,
                             const std::string& arch, const std::string& extra = "") {
  const auto out = tmp.path() / name;
  auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario(scenario_name).string(),
                               scenario(arch).string(), out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

// smart_mas_rule.yaml's smart_chain (its network is rule_mas.yaml's), as
// --set overrides onto another architecture's orchestrator, with dwell
// @p dwell_s and every trend gain @p gain. The supervisor is not taken.
std::string smart_overrides(double dwell_s = 0.0, double gain = 0.0) {
  const auto doc = arcmas::load_yaml_file(scenario("smart_mas_rule"));
  json p = doc.json.at("orchestrator").at("params");
  REQUIRE(p.at("mvs") == arcmas::load_yaml_file(scenario("rule_mas")).json.at("orchestrator").at("params").at("mvs"));
  p["dwell"] = dwell_s;
  for (auto& [cv, g] : p.at("trend").at("gains").items()) g["value"] = gain;
  std::string out = "--set orchestrator.plugin=smart_chain";
  for (const char* key : {"dwell", "takeover_margin", "hold_band", "trend", "guards"}) {
    const std::string v = p.at(key).dump();
    REQUIRE(v.find('\'') == std::string::npos);
    out += fmt::format(" --set 'orchestrator.params.{}={}'", key, v);
  }
  return out;
}

// Every file of @p a equals @p b's, but for what names the architecture
// (the manifest), the wall-clock latencies of LLM calls, and the smart key
// of the orchestrator log, which must record no adjustment at all.
void require_same_run(const std::filesystem::path& a, const std::filesystem::path& b) {
  const auto ta = read_tree(a), tb = read_tree(b);
  REQUIRE(ta.size() == tb.size());
  REQUIRE(ta.count("trajectory.csv") == 1);
  REQUIRE(ta.count("orchestrator.jsonl") == 1);
  for (const auto& [name, text] : ta) {
    INFO("file " << name);
    REQUIRE(tb.count(name) == 1);
    const std::string& other = tb.at(name);
    if (name == "manifest.json") {
      CHECK(json::parse(text).at("status") == "complete");
      CHECK(json::parse(other).at("status") == "complete");
    } else if (name == "llm/calls.jsonl") {
      auto la = lines_of(text), lb = lines_of(other);
      REQUIRE(la.size() == lb.size());
      CHECK(la.size() > 100);
      for (std::size_t i = 0; i < la.size(); ++i) {
        la[i].erase("latency_s");
        lb[i].erase("latency_s");
        REQUIRE(la[i] == lb[i]);
      }
    } else if (name == "orchestrator.jsonl") {
      auto la = lines_of(text), lb = lines_of(other);
      REQUIRE(la.size() == lb.size());
      CHECK(la.size() > 100);
      for (std::size_t i = 0; i < la.size(); ++i) {
        REQUIRE(lb[i]["detail"].contains("smart"));
        const json smart = lb[i]["detail"]["smart"];
        REQUIRE(smart["trend"].empty());
        REQUIRE(smart["held"].empty());
        REQUIRE(smart["guarded"].empty());
        REQUIRE(smart["in_force"] == json{{"dwell_s", 0.0}, {"k_trend_C", 0.0}, {"k_trend_T", 0.0}});
        lb[i]["detail"].erase("smart");
        REQUIRE(la[i] == lb[i]);
      }
    } else {
      CHECK(text.size() > 0);
      CHECK(text == other);
    }
  }
}

}  // namespace

TEST_CASE("zero-knob swap: smart_chain with its knobs off runs as selector_chain, byte for byte", "[slow]") {
  TempDir tmp("e2e-smart-swap");
  const std::string overrides = smart_overrides();
  for (const char* s : {"case_iib", "mixed_4day", "harsh_day"}) {
    INFO("scenario " << s);
    {
      INFO("rule_mas vs rule_mas under smart_chain");
      require_same_run(run_ok(tmp, std::string(s) + "-rule", s, "rule_mas"),
                       run_ok(tmp, std::string(s) + "-smart-rule", s, "rule_mas", overrides));
    }
    {
      INFO("llm_mas_b vs llm_mas_b under smart_chain");
      require_same_run(run_ok(tmp, std::string(s) + "-llm", s, "llm_mas_b"),
                       run_ok(tmp, std::string(s) + "-smart-llm", s, "llm_mas_b", overrides));
    }
  }
}

TEST_CASE("smart_chain with its knobs on: logged adjustments, and the freeze guard on the run") {
  TempDir tmp("e2e-smart-on");
  const auto off = run_ok(tmp, "off", "case_iib", "rule_mas");
  const auto on = run_ok(tmp, "on", "case_iib", "rule_mas", smart_overrides(120, 300));
  CHECK(read_file(off / "trajectory.csv") != read_file(on / "trajectory.csv"));

  // T measured at each arbitration (the orchestrator runs on the sample grid).
  const auto rows = read_csv(on / "trajectory.csv");
  const auto& h = rows[0];
  const std::size_t t_col = 0, T_col = std::find(h.begin(), h.end(), "T_meas") - h.begin();
  REQUIRE(T_col < h.size());
  std::map<std::string, double> T_at;
  for (std::size_t i = 1; i < rows.size(); ++i) T_at[rows[i][t_col]] = std::stod(rows[i][T_col]);

  std::size_t biased = 0, held = 0, guarded = 0, cold = 0;
  for (const auto& line : lines_of(read_file(on / "orchestrator.jsonl"))) {
    const json& smart = line["detail"]["smart"];
    REQUIRE(smart["in_force"] == json{{"dwell_s", 120.0}, {"k_trend_C", 300.0}, {"k_trend_T", 300.0}});
    biased += smart["trend"].size();
    held += smart["held"].size();
    guarded += smart["guarded"].size();
    const std::string t = fmt::format("{}", line["t"].get<double>());
    if (T_at.count(t) && T_at[t] < 3.0) {
      ++cold;
      for (const auto& [agent, bias] : smart["trend"].items()) {
        INFO("t = " << t << ", agent " << agent);
        CHECK(bias.get<double>() <= 0.0);  // no push raises the fan below 3 degC
      }
    }
    for (const auto& [agent, bias] : smart["trend"].items()) CHECK(std::fabs(bias.get<double>()) <= 20.0);
  }
  INFO("biased " << biased << ", held " << held << ", guarded " << guarded << ", cold lines " << cold);
  CHECK(biased > 0);
  CHECK(guarded > 0);
  CHECK(cold > 0);
}
