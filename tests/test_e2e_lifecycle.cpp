// The run directory's life: running -> complete | failed | interrupted,
// nothing partial left behind when a run is stopped or killed; a run
// stopped by a signal resumes to the run that was not stopped.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

// Starts a long run, lets it work for a while, sends `sig`, waits.
int run_and_signal(const std::filesystem::path& out, int sig, const char* duration = "duration=300d",
                   int wait_ms = 700) {
  pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string cli = cli_path().string(), s = scenario("mixed_4day").string(),
                      a = scenario("arc_mas").string(), o = out.string();
    execl(cli.c_str(), cli.c_str(), "run", s.c_str(), a.c_str(), "--out", o.c_str(), "-q", "--set", duration,
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the run has written some rows, then a little more.
  for (int i = 0; i < 200 && !std::filesystem::exists(out / "trajectory.csv"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
  kill(pid, sig);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

// After SIGKILL the last line may be torn at a page boundary (see
// drop_torn_tail); every line before it must be whole.
void require_whole_lines(const std::filesystem::path& file, std::size_t min_lines, bool killed = false) {
  const std::string text = killed ? drop_torn_tail(read_file(file)) : read_file(file);
  REQUIRE(!text.empty());
  CHECK(text.back() == '\n');
  auto rows = parse_csv(text);
  CHECK(rows.size() >= min_lines);
  for (const auto& row : rows) REQUIRE(row.size() == rows[0].size());
}

}  // namespace

TEST_CASE("a complete run says so and has metrics") {
  TempDir tmp("life-complete");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=600", scenario("case_iib").string(),
                               scenario("arc").string(), out.string()));
  REQUIRE(r.exit_code == 0);
  auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "complete");
  CHECK(m.at("engine").at("name") == "arcmas");
  CHECK(m.at("inputs").size() == 2);
  CHECK(m.at("inputs")[0].at("sha256").get<std::string>().size() == 64);
  CHECK(m.at("plugins").size() >= 2);
  CHECK(m.at("config").at("duration") == 600);
  CHECK(std::filesystem::exists(out / "metrics.json"));
  CHECK_THAT(r.output, Catch::Contains("run directory: " + out.string()));
  CHECK_THAT(r.output, Catch::Contains("T_min"));
}

TEST_CASE("a run stopped by SIGTERM is marked interrupted and keeps whole lines") {
  TempDir tmp("life-term");
  const auto out = tmp.path() / "run";
  int status = run_and_signal(out, SIGTERM);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "interrupted");
  CHECK_THAT(m.at("error").get<std::string>(), Catch::Contains("interrupted"));
  CHECK_FALSE(std::filesystem::exists(out / "metrics.json"));
  require_whole_lines(out / "trajectory.csv", 100);
}

TEST_CASE("a run stopped by SIGTERM resumes to the run that was not stopped, byte for byte") {
  TempDir tmp("life-term-resume");
  const auto out = tmp.path() / "run";
  const auto whole = tmp.path() / "whole";
  int status = run_and_signal(out, SIGTERM, "duration=30d", 200);
  REQUIRE(WIFEXITED(status));
  auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  // A run quicker than the signal completes; then there is nothing to resume.
  if (m.at("status") == "complete") FAIL("the run completed before the signal; give it a longer duration");
  REQUIRE(m.at("status") == "interrupted");
  auto resumed = run_cli(fmt::format("resume {} -q", out.string()));
  INFO(resumed.output);
  REQUIRE(resumed.exit_code == 0);
  m = nlohmann::json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "complete");
  CHECK_FALSE(m.contains("error"));
  CHECK(m.at("resumes").size() == 1);
  auto clean = run_cli(fmt::format("run {} {} --out {} -q --set duration=30d", scenario("mixed_4day").string(),
                                   scenario("arc_mas").string(), whole.string()));
  REQUIRE(clean.exit_code == 0);
  for (const char* file : {"trajectory.csv", "metrics.json", "orchestrator.jsonl"})
    CHECK(read_file(out / file) == read_file(whole / file));
}

TEST_CASE("a killed run leaves a running manifest and only whole lines") {
  TempDir tmp("life-kill");
  const auto out = tmp.path() / "run";
  int status = run_and_signal(out, SIGKILL);
  CHECK(WIFSIGNALED(status));
  auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "running");
  CHECK_FALSE(std::filesystem::exists(out / "metrics.json"));
  // Flushed at least every 100 ms: after ~0.7 s of running there are rows.
  require_whole_lines(out / "trajectory.csv", 100, true);
  for (const auto& e : std::filesystem::directory_iterator(out / "agents")) {
    const std::string text = drop_torn_tail(read_file(e.path()));
    if (text.empty()) continue;
    CHECK(text.back() == '\n');
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) CHECK_NOTHROW(nlohmann::json::parse(line));
  }
}

TEST_CASE("a run-time failure exits 1 with a failed manifest") {
  // A solver that cannot take a step: the adaptive ERK with max_step far
  // below what the 2 s grid needs with a step budget that cannot reach it.
  TempDir tmp("life-fail");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format(
      "run {} {} --out {} -q --set duration=60 --set solver.method=arkode_erk "
      "--set solver.max_step=0.00001",
      scenario("case_iib").string(), scenario("arc").string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("ERKStepEvolve"));
  auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "failed");
  CHECK_FALSE(std::filesystem::exists(out / "metrics.json"));
}
