// Same inputs and binary, same outputs: every file of the run directory is
// byte-identical between two runs, the manifest apart from its wall-clock
// section.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <sstream>

#include <fmt/format.h>

#include "arcmas/toolkit/request_hash.hpp"
#include "test_support.hpp"

using namespace arcmas::test;

TEST_CASE("two runs of the same inputs give byte-identical run directories") {
  TempDir tmp("e2e-determinism");
  for (const char* arch : {"arc", "arc_mas", "rule_mas", "llm_mas_b", "smart_mas_rule"}) {
    INFO("architecture " << arch);
    std::vector<std::map<std::string, std::string>> runs;
    for (int i = 0; i < 2; ++i) {
      const auto out = tmp.path() / fmt::format("{}-{}", arch, i);
      auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=8h", scenario("case_iib").string(),
                                   scenario(arch).string(), out.string()));
      INFO(r.output);
      REQUIRE(r.exit_code == 0);
      runs.push_back(read_tree(out));
    }
    REQUIRE(runs[0].size() == runs[1].size());
    for (const auto& [name, text] : runs[0]) {
      INFO("file " << name);
      REQUIRE(runs[1].count(name) == 1);
      if (name == "llm/calls.jsonl") {
        // The cassette carries wall-clock latencies; everything else in it
        // must repeat.
        std::istringstream a(text), b(runs[1].at(name));
        std::string la, lb;
        std::size_t lines = 0;
        while (std::getline(a, la) && std::getline(b, lb)) {
          auto ja = nlohmann::json::parse(la), jb = nlohmann::json::parse(lb);
          ja.erase("latency_s");
          jb.erase("latency_s");
          CHECK(ja == jb);
          ++lines;
        }
        CHECK(lines > 100);
      } else if (name == "manifest.json") {
        auto a = nlohmann::json::parse(text), b = nlohmann::json::parse(runs[1].at(name));
        CHECK(a.at("status") == "complete");
        CHECK(a.contains("wall"));
        a.erase("wall");
        b.erase("wall");
        // The cassette's size and hash follow its wall-clock latencies.
        for (auto* m : {&a, &b})
          for (const char* cassette : {"llm/calls.jsonl", "llm/calls.jsonl.gz", "llm/calls.jsonl.zst"})
            if (m->contains("files")) (*m)["files"].erase(cassette);
        CHECK(a == b);
      } else {
        CHECK(text == runs[1].at(name));
      }
    }
    CHECK(runs[0].count("trajectory.csv") == 1);
    CHECK(runs[0].count("metrics.json") == 1);
  }
}

TEST_CASE("a different seed changes the noise and only the noise") {
  TempDir tmp("e2e-seed");
  const auto a = tmp.path() / "s11", b = tmp.path() / "s12";
  for (const auto& [dir, seed] : {std::pair{a, 11}, std::pair{b, 12}}) {
    auto r = run_cli(fmt::format("run {} {} --out {} -q --seed {} --set duration=600", scenario("case_iib").string(),
                                 scenario("arc").string(), dir.string(), seed));
    REQUIRE(r.exit_code == 0);
  }
  auto ra = read_csv(a / "trajectory.csv"), rb = read_csv(b / "trajectory.csv");
  REQUIRE(ra.size() == rb.size());
  const auto& h = ra[0];
  const auto col = [&](const char* name) { return static_cast<std::size_t>(std::find(h.begin(), h.end(), name) - h.begin()); };
  // t = 0: the same true state, different measurements.
  CHECK(ra[1][col("C")] == rb[1][col("C")]);
  CHECK(ra[1][col("C_meas")] != rb[1][col("C_meas")]);
  auto ma = nlohmann::json::parse(read_file(a / "manifest.json"));
  CHECK(ma.at("seed") == 11);
  CHECK(nlohmann::json::parse(read_file(b / "manifest.json")).at("seed") == 12);
}

TEST_CASE("an LLM run's cassette is the same at every output level, and a metrics-only run replays from it") {
  // With metrics-only outputs the llm agents keep no record, so they tell
  // the host they do not read the request's hash, and the cassette's
  // writer thread takes it: the lines must be those of a full run, each
  // hash the SHA-256 of its request.
  TempDir tmp("e2e-levels-cassette");
  std::map<std::string, std::vector<nlohmann::json>> cassettes;
  for (const char* level : {"full", "metrics"}) {
    const auto out = tmp.path() / level;
    auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=4h --set outputs.level={}",
                                 scenario("case_iib").string(), scenario("llm_mas_b").string(), out.string(), level));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    std::istringstream in(read_file(out / "llm" / "calls.jsonl"));
    for (std::string line; std::getline(in, line);) {
      auto j = nlohmann::json::parse(line);
      CHECK(j.at("request_hash") == arcmas::llm_request::request_hash_of(j.at("request")));
      j.erase("latency_s");
      cassettes[level].push_back(std::move(j));
    }
  }
  CHECK(cassettes["full"].size() == 6 * 240);  // six agents, a 60 s poll, 4 h
  CHECK(cassettes["metrics"] == cassettes["full"]);
  auto r = run_cli(fmt::format("replay {} --out {}", (tmp.path() / "metrics").string(), (tmp.path() / "again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, !Catch::Contains("differs"));
}
