// arcmas replay: a run again from its directory alone, every LLM call
// answered from its cassette, byte for byte; an edited answer is named
// where it first changes the outputs. (llm_mas_b against the loopback
// server: test_e2e_replay_llm.cpp.)
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::filesystem::path run_ok(const std::filesystem::path& out, const std::string& scen, const std::string& arch,
                             const std::string& extra) {
  const auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario(scen).string(), scenario(arch).string(),
                                     out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

}  // namespace

TEST_CASE("replay reproduces arc, rule_mas and llm_mas_b (emulated) byte for byte from the run directory alone") {
  for (const char* arch : {"arc", "rule_mas", "llm_mas_b"}) {
    DYNAMIC_SECTION(arch) {
      TempDir tmp(std::string("replay-") + arch);
      // The scenario files are copied in and removed after the run: the
      // replay must not need them, nor the prompt templates beside them.
      const auto src = tmp.path() / "src";
      std::filesystem::create_directories(src);
      for (const std::string& f : {std::string("case_iib.yaml"), std::string(arch) + ".yaml"})
        std::filesystem::copy(scenario("case_iib").parent_path() / f, src / f);
      std::filesystem::copy(scenario("case_iib").parent_path() / "prompts", src / "prompts");
      const auto run = tmp.path() / "run";
      auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=2h --seed 7", (src / "case_iib.yaml").string(),
                                   (src / (std::string(arch) + ".yaml")).string(), run.string()));
      REQUIRE(r.exit_code == 0);
      std::filesystem::remove_all(src);
      r = run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "again").string()));
      INFO(r.output);
      CHECK(r.exit_code == 0);
      CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));
      // Independently of the command's own comparison.
      CHECK(run_outputs(run, true) == run_outputs(tmp.path() / "again", true));
      const auto m = nlohmann::json::parse(read_file(tmp.path() / "again" / "manifest.json"));
      CHECK(m.at("config") == nlohmann::json::parse(read_file(run / "manifest.json")).at("config"));
      if (std::string(arch) == "llm_mas_b") {
        CHECK(std::filesystem::exists(run / "llm" / "calls.jsonl"));
        CHECK(m.at("prompts").size() == 3);
        // The stand-in stays labelled in what it answered.
        CHECK_THAT(read_file(tmp.path() / "again" / "agents" / "tc_5.jsonl"), Catch::Contains("[emulated]"));
        // And in both manifests: the emulated plugin's schema says it is a
        // stand-in, the run records it, and the replay keeps the entry.
        for (const auto& dir : {run, tmp.path() / "again"}) {
          INFO(dir.string());
          const auto manifest = nlohmann::json::parse(read_file(dir / "manifest.json"));
          bool marked = false;
          for (const auto& p : manifest.at("plugins"))
            if (p.at("role") == "llm:operator") marked = p.value("stand_in", false);
          CHECK(marked);
        }
      }
    }
  }
}

TEST_CASE("replay after editing one cassette answer names the first divergence") {
  TempDir tmp("replay-edit");
  const auto run = run_ok(tmp.path() / "run", "case_iib", "llm_mas_b", "--set duration=1h");
  // tc_heater's answer at t = 1800 s, turned from its mode to another.
  const auto cassette = run / "llm" / "calls.jsonl";
  std::string edited;
  int line_no = 0, changed = 0;
  std::istringstream in(read_file(cassette));
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    auto j = nlohmann::json::parse(line);
    if (j.at("t") == 1800 && j.at("agent") == "tc_heater") {
      auto a = nlohmann::json::parse(j.at("response").get<std::string>());
      a["mode"] = a.at("mode") == "SATURATED" ? "IDLE" : "SATURATED";
      a["intensity"] = a.at("mode") == "SATURATED" ? 100 : 0;
      j["response"] = a.dump();
      ++changed;
    }
    edited += j.dump() + "\n";
  }
  REQUIRE(changed == 1);
  write_file(cassette, edited);
  const auto r = run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, !Catch::Contains("reproduced byte for byte"));
  // The first record to change is that agent's, at that time: its 31st
  // poll (one a minute from t = 0), the mode field.
  CHECK_THAT(r.output, Catch::Contains("first difference at agents/tc_heater.jsonl:31:"));
  CHECK_THAT(r.output, Catch::Contains("(t = 1800 s)"));
  // The changed heater command makes later requests new: the cassette has no answer for them.
  CHECK_THAT(r.output, Catch::Contains("no recorded answer"));
}

TEST_CASE("replay: a changed plugin is a warning, and an error with --strict, and bad input exits 2") {
  TempDir tmp("replay-strict");
  const auto run = run_ok(tmp.path() / "run", "case_iib", "arc", "--set duration=600");
  auto m = nlohmann::json::parse(read_file(run / "manifest.json"));
  for (auto& p : m.at("plugins"))
    if (p.at("role") == "plant") p["sha256"] = std::string(64, '0');
  write_file(run / "manifest.json", m.dump(2) + "\n");
  auto r = run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "a").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("[warning] plugin 'cowbarn' (plant)"));
  CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte (1 plugin(s) changed"));
  r = run_cli(fmt::format("replay {} --strict --out {}", run.string(), (tmp.path() / "b").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("manifest.json: plugins: plugin 'cowbarn' (plant)"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "b"));

  // An existing run directory at --out: the error's advice is a flag replay has.
  r = run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "a").string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("a: run directory exists; use --force to replace it or --out to choose another"));
  r = run_cli(fmt::format("replay {} --out {} --force", run.string(), (tmp.path() / "a").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));

  write_file(tmp.path() / "bad" / "manifest.json", "{\"engine\": {\"name\": \"arcmas\"},\n \"config\": [1,}\n");
  r = run_cli(fmt::format("replay {} --out {}", (tmp.path() / "bad").string(), (tmp.path() / "c").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("manifest.json:2:"));
}
