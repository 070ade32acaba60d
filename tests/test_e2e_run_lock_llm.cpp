// One writer per run (output/run_lock.hpp), through the real CLI: llm_mas_b
// on Case IIB against the loopback test server, whose latency keeps each
// run alive for a few seconds, so that a second writer really meets the
// first. A second sweep into the same directory, two sweeps started
// together, a resume beside the live run, two resumes of one killed run and
// a --force over a live run: each second writer is refused (naming the
// holder) or finds the run complete, and every run ends equal to a clean
// run of the same inputs; compare --force leaves a live compare's runs
// alone; a race of two sweeps, 20 times, is the slow case.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "llm_test_server.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// 150 ms a request: a 600 s run (10 polls) lives about 1.5 s, a 1200 s one 3 s.
constexpr std::chrono::milliseconds kLatency{150};

std::string backend(const LlmTestServer& server) {
  return fmt::format("llm_backends.operator={{plugin: openai_compat, base_url: '{}', model: m, retries: 0}}",
                     server.base_url());
}

/** A 4-run campaign (llm_mas_b, seeds 1-4, 600 s) against @p server. */
fs::path write_campaign(const fs::path& dir, const LlmTestServer& server) {
  const fs::path p = dir / "race.yaml";
  write_file(p, fmt::format("name: race\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2, 3, 4]\n"
                            "set: [\"duration=600\", \"{}\"]\n",
                            scenario("case_iib").string(), scenario("llm_mas_b").string(), backend(server)));
  return p;
}

std::vector<std::string> run_args(const fs::path& out, const LlmTestServer& server) {
  return {"run", scenario("case_iib").string(), scenario("llm_mas_b").string(), "--out", out.string(), "-q",
          "--set", "duration=1200", "--set", backend(server)};
}

/** A run's outputs with the wall times taken out (the backend's measured
 *  latencies): what two runs of the same inputs and answers share. A line
 *  that does not parse is kept as it is, so that it shows as a difference. */
std::map<std::string, std::string> comparable(const fs::path& dir) {
  try {
    return run_outputs_without_latencies(dir);
  } catch (const std::exception& e) {
    return {{"(unreadable)", e.what()}};
  }
}

/** Where the outputs of two runs differ: the first differing line of each
 *  file that differs; empty when they are the same. */
std::string differences(const fs::path& a, const fs::path& b) {
  const auto fa = comparable(a), fb = comparable(b);
  std::string out;
  for (const auto& [name, text] : fa) {
    const auto it = fb.find(name);
    if (it == fb.end()) {
      out += name + ": only in " + a.string() + "\n";
      continue;
    }
    if (it->second == text) continue;
    std::istringstream ia(text), ib(it->second);
    std::string la, lb;
    int n = 0;
    while (true) {
      ++n;
      const bool ga = static_cast<bool>(std::getline(ia, la)), gb = static_cast<bool>(std::getline(ib, lb));
      if (!ga || !gb || la != lb) {
        out += fmt::format("{}:{}: {} | {}\n", name, n, la.substr(0, 300), lb.substr(0, 300));
        break;
      }
    }
  }
  for (const auto& [name, text] : fb)
    if (!fa.count(name)) out += name + ": only in " + b.string() + "\n";
  return out;
}

struct Ended {
  int exit_code{-1};
  std::string output;
};

/** Wait for the process @p pid whose output goes to @p log. */
Ended wait_for(int pid, const fs::path& log) {
  int status = 0;
  waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), read_file(log)};
}

int spawn_logged(const std::vector<std::string>& args, const fs::path& log) {
  return spawn_process(cli_path().string(), args, log);
}

/** Until the run directory @p dir has its manifest (the run has begun). */
void wait_for_manifest(const fs::path& dir) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(dir / "manifest.json") && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(fs::exists(dir / "manifest.json"));
}

/** What is wrong with sweep @p s of the race: it must complete every run, or
 *  leave the ones another process writes to it (and fail nothing else). */
std::string judge_sweep(const Ended& s) {
  if (s.exit_code == 0) return "";
  if (s.exit_code == 1 && s.output.find("in use by another process") != std::string::npos &&
      s.output.find("run directory in use by pid ") != std::string::npos &&
      s.output.find(", 0 failed") != std::string::npos)
    return "";
  return fmt::format("exit {}: {}", s.exit_code, s.output);
}

/** Two sweeps of the campaign into @p out, the second started @p delay after
 *  the first; the problems found, none when each was refused or complete
 *  and every run equals @p clean's. */
std::vector<std::string> race(const fs::path& campaign, const fs::path& out, const fs::path& clean,
                              std::chrono::milliseconds delay) {
  const std::vector<std::string> args = {"sweep", campaign.string(), "--out", out.string(), "-j", "2"};
  const fs::path log_a = out.string() + ".a.log", log_b = out.string() + ".b.log";
  const int a = spawn_logged(args, log_a);
  std::this_thread::sleep_for(delay);
  const int b = spawn_logged(args, log_b);
  const Ended ea = wait_for(a, log_a), eb = wait_for(b, log_b);
  std::vector<std::string> problems;
  for (const auto& [who, e] : {std::pair{"first sweep", ea}, std::pair{"second sweep", eb}})
    if (auto p = judge_sweep(e); !p.empty()) problems.push_back(fmt::format("{}: {}", who, p));
  for (const auto& id : plan_run_ids(clean)) {
    const fs::path run = out / "runs" / id;
    const json m = json::parse(read_file(run / "manifest.json"), nullptr, false);
    if (!m.is_object() || m.value("status", "") != "complete")
      problems.push_back(fmt::format("run {}: manifest {}", id, m.is_object() ? m.value("status", "?") : "unreadable"));
    else if (const auto d = differences(run, clean / "runs" / id); !d.empty())
      problems.push_back(fmt::format("run {}: its outputs differ from the clean sweep's: {}", id, d));
  }
  // Nothing left behind but the runs and their results.
  for (const auto& e : fs::directory_iterator(out / "runs"))
    if (e.path().filename().string().front() == '.')
      problems.push_back(fmt::format("left behind: {}", e.path().filename().string()));
  return problems;
}

}  // namespace

TEST_CASE("a second sweep into the same directory a second later leaves every run as a clean sweep does") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-second-sweep");
  const fs::path campaign = write_campaign(tmp.path(), server);
  const fs::path clean = tmp.path() / "clean";
  const auto r = run_cli(fmt::format("-q sweep {} --out {} -j 2", campaign.string(), clean.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto problems = race(campaign, tmp.path() / "out", clean, std::chrono::milliseconds(1000));
  INFO(fmt::format("{}", fmt::join(problems, "\n")));
  CHECK(problems.empty());
  // A third sweep finds every run complete, its files as recorded.
  const auto again = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), (tmp.path() / "out").string()));
  INFO(again.output);
  CHECK(again.exit_code == 0);
  CHECK_THAT(again.output, Catch::Contains("4 already complete, 0 run, 0 failed"));
}

TEST_CASE("two sweeps started at the same instant share the runs, each run written once") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-same-instant");
  const fs::path campaign = write_campaign(tmp.path(), server);
  const fs::path clean = tmp.path() / "clean";
  const auto r = run_cli(fmt::format("-q sweep {} --out {} -j 2", campaign.string(), clean.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto problems = race(campaign, tmp.path() / "out", clean, std::chrono::milliseconds(0));
  INFO(fmt::format("{}", fmt::join(problems, "\n")));
  CHECK(problems.empty());
}

TEST_CASE("resume beside the live run is refused, naming the run's pid, and the run ends as a clean one") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-resume-live");
  const fs::path clean = tmp.path() / "clean", out = tmp.path() / "out";
  const int reference = spawn_logged(run_args(clean, server), tmp.path() / "clean.log");
  const int live = spawn_logged(run_args(out, server), tmp.path() / "out.log");
  wait_for_manifest(out);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto r = run_cli("resume " + out.string());
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(fmt::format("run directory in use by pid {} on host ", live)));
  CHECK_THAT(r.output, Catch::Contains(" run ") && Catch::Contains("--out " + out.string()));
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  const Ended e = wait_for(live, tmp.path() / "out.log");
  INFO(e.output);
  CHECK(e.exit_code == 0);
  CHECK(wait_for(reference, tmp.path() / "clean.log").exit_code == 0);
  const json m = json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "complete");
  CHECK_FALSE(m.contains("resumes"));
  CHECK(differences(out, clean) == "");
  CHECK_FALSE(fs::exists(tmp.path() / ".out.lock"));
}

TEST_CASE("of two resumes of one killed run, one finishes it and the other is refused") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-two-resumes");
  const fs::path clean = tmp.path() / "clean", out = tmp.path() / "out";
  const int reference = spawn_logged(run_args(clean, server), tmp.path() / "clean.log");
  const int victim = spawn_logged(run_args(out, server), tmp.path() / "out.log");
  wait_for_manifest(out);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  REQUIRE(kill_after(victim, std::chrono::microseconds(0)));
  // The killed holder's lock file is left, with its text: not a live holder.
  CHECK(fs::exists(tmp.path() / ".out.lock"));
  const int a = spawn_logged({"resume", out.string()}, tmp.path() / "a.log");
  const int b = spawn_logged({"resume", out.string()}, tmp.path() / "b.log");
  const Ended ea = wait_for(a, tmp.path() / "a.log"), eb = wait_for(b, tmp.path() / "b.log");
  CHECK(wait_for(reference, tmp.path() / "clean.log").exit_code == 0);
  INFO("first: " << ea.exit_code << " " << ea.output << "\nsecond: " << eb.exit_code << " " << eb.output);
  CHECK((ea.exit_code == 0) + (eb.exit_code == 0) == 1);
  for (const Ended* e : {&ea, &eb}) {
    if (e->exit_code == 0) continue;
    CHECK(e->exit_code == 2);
    // Refused while the other resumes, or after it finished the run.
    const bool refused = e->output.find("run directory in use by pid ") != std::string::npos &&
                         e->output.find(" resume " + out.string()) != std::string::npos;
    const bool found_complete = e->output.find("the run is 'complete'") != std::string::npos;
    CHECK((refused || found_complete));
    CHECK(e->output.find(fmt::format("pid {} ", victim)) == std::string::npos);
  }
  const json m = json::parse(read_file(out / "manifest.json"));
  CHECK(m.at("status") == "complete");
  CHECK(m.at("resumes").size() == 1);
  CHECK(differences(out, clean) == "");
}

TEST_CASE("run --force does not replace a run directory a live run writes") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-force");
  const fs::path clean = tmp.path() / "clean", out = tmp.path() / "out";
  const int reference = spawn_logged(run_args(clean, server), tmp.path() / "clean.log");
  const int live = spawn_logged(run_args(out, server), tmp.path() / "out.log");
  wait_for_manifest(out);
  auto args = run_args(out, server);
  args.push_back("--force");
  const Ended r = wait_for(spawn_logged(args, tmp.path() / "force.log"), tmp.path() / "force.log");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains(fmt::format("run directory in use by pid {} ", live)));
  const Ended e = wait_for(live, tmp.path() / "out.log");
  CHECK(wait_for(reference, tmp.path() / "clean.log").exit_code == 0);
  INFO(e.output);
  CHECK(e.exit_code == 0);
  CHECK(json::parse(read_file(out / "manifest.json")).at("status") == "complete");
  CHECK(differences(out, clean) == "");
}

TEST_CASE("compare --force does not remove the runs a live compare writes in its directory") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-compare");
  const fs::path out = tmp.path() / "cmp";
  const std::vector<std::string> args = {"compare", scenario("case_iib").string(), scenario("llm_mas_b").string(),
                                         "--seeds", "1", "--out", out.string(), "--set", "duration=1200",
                                         "--set", backend(server)};
  const int live = spawn_logged(args, tmp.path() / "live.log");
  wait_for_manifest(out / "runs" / "llm_mas_b-seed1");
  auto forced = args;
  forced.push_back("--force");
  const Ended r = wait_for(spawn_logged(forced, tmp.path() / "forced.log"), tmp.path() / "forced.log");
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("llm_mas_b-seed1: run directory in use by pid "));
  const Ended e = wait_for(live, tmp.path() / "live.log");
  INFO(e.output);
  CHECK(e.exit_code == 0);
  CHECK(json::parse(read_file(out / "runs" / "llm_mas_b-seed1" / "manifest.json")).at("status") == "complete");
  CHECK(fs::exists(out / "table.md"));
}

TEST_CASE("two sweeps 0, 0.5 and 1 s apart into one directory, 20 times: each refused or as a clean sweep",
          "[slow]") {
  LlmTestServer server;
  server.set_latency(kLatency);
  TempDir tmp("e2e-lock-race");
  const fs::path campaign = write_campaign(tmp.path(), server);
  const fs::path clean = tmp.path() / "clean";
  const auto r = run_cli(fmt::format("-q sweep {} --out {} -j 2", campaign.string(), clean.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::chrono::milliseconds delays[] = {std::chrono::milliseconds(0), std::chrono::milliseconds(500),
                                              std::chrono::milliseconds(1000)};
  int refused = 0;
  for (int k = 0; k < 20; ++k) {
    const fs::path out = tmp.path() / fmt::format("try{}", k);
    const auto problems = race(campaign, out, clean, delays[k % 3]);
    INFO(fmt::format("try {} ({} ms apart):\n{}", k, delays[k % 3].count(), fmt::join(problems, "\n")));
    CHECK(problems.empty());
    refused += read_file(out.string() + ".a.log").find("in use by another process") != std::string::npos ||
               read_file(out.string() + ".b.log").find("in use by another process") != std::string::npos;
    fs::remove_all(out);
  }
  // The race was real: in some tries a sweep met the other's live runs.
  WARN(refused << " of 20 tries had a sweep leave runs to the other");
  CHECK(refused > 0);
}
