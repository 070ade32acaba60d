// The runner with a stand-in worker (a shell script in place of the arcmas
// binary): results in job order, failure isolation with the last error
// line, signals, the parallel width, and the progress line.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "campaign/runner.hpp"
#include "test_support.hpp"

using namespace arcmas;
namespace fs = std::filesystem;

namespace {

// Called as `worker -q run SCENARIO ARCH --out DIR --force [--seed N]`; what
// it does is chosen by SCENARIO. Each run notes its start and end (ns) in
// DIR.times so the test can count how many ran at once.
const char* kWorker = R"sh(#!/bin/sh
[ "$1" = "-q" ] && [ "$2" = "run" ] && [ "$5" = "--out" ] && [ "$7" = "--force" ] || { echo "error: bad arguments: $*" >&2; exit 3; }
case "$3" in
  ok) exit 0 ;;
  fail) echo "[warning] something first" >&2; echo "error: $4 broke (seed $9)" >&2; echo "run directory (failed): $6" >&2; exit 1 ;;
  quiet) exit 4 ;;
  killed) kill -9 $$ ;;
  slow) echo "$(date +%s%N) start" >> "$6.times"; sleep 0.3; echo "$(date +%s%N) end" >> "$6.times"; exit 0 ;;
esac
exit 5
)sh";

fs::path write_worker(const fs::path& dir) {
  const auto p = dir / "worker.sh";
  test::write_file(p, kWorker);
  ::chmod(p.c_str(), 0755);
  return p;
}

RunJob job(const fs::path& dir, const std::string& what, int n) {
  RunJob j;
  j.name = fmt::format("{}-{}", what, n);
  j.scenario = what;
  j.architecture = fmt::format("arch{}", n);
  j.seed = n;
  j.out = dir / j.name;
  j.stderr_file = dir / (j.name + ".stderr");
  return j;
}

}  // namespace

TEST_CASE("runner: one result per job in the order given, a failure is isolated with its last error line") {
  test::TempDir tmp("runner-results");
  RunnerOptions o;
  o.executable = write_worker(tmp.path());
  o.jobs = 2;
  o.progress = nullptr;
  const std::vector<RunJob> jobs = {job(tmp.path(), "ok", 1), job(tmp.path(), "fail", 2), job(tmp.path(), "ok", 3),
                                    job(tmp.path(), "quiet", 4), job(tmp.path(), "killed", 5)};
  const auto r = run_jobs(jobs, o);
  REQUIRE(r.size() == jobs.size());
  CHECK(r[0].ok());
  CHECK(r[0].error.empty());
  CHECK_FALSE(r[1].ok());
  CHECK(r[1].exit_code == 1);
  CHECK(r[1].error == "arch2 broke (seed 2)");
  CHECK(r[2].ok());
  CHECK(r[3].exit_code == 4);
  CHECK(r[3].error == "exited with code 4");
  CHECK(r[4].started);
  CHECK(r[4].signal == 9);
  CHECK(r[4].error == "killed by signal 9");
  CHECK_THAT(test::read_file(jobs[1].stderr_file), Catch::Contains("[warning] something first"));
  CHECK_FALSE(runner_interrupted());
}

TEST_CASE("runner: no more than --jobs workers at once") {
  test::TempDir tmp("runner-width");
  for (unsigned width : {1u, 3u}) {
    RunnerOptions o;
    o.executable = write_worker(tmp.path());
    o.jobs = width;
    o.progress = nullptr;
    std::vector<RunJob> jobs;
    for (int i = 0; i < 6; ++i) jobs.push_back(job(tmp.path() / std::to_string(width), "slow", i));
    for (const auto& r : run_jobs(jobs, o)) CHECK(r.ok());
    std::vector<std::pair<long long, int>> events;
    for (const auto& j : jobs) {
      std::istringstream in(test::read_file(j.out.string() + ".times"));
      long long t;
      std::string what;
      while (in >> t >> what) events.push_back({t, what == "start" ? 1 : -1});
    }
    REQUIRE(events.size() == 12);
    std::sort(events.begin(), events.end());
    int now = 0, most = 0;
    for (const auto& [t, d] : events) most = std::max(most, now += d);
    INFO("width " << width);
    CHECK(most <= static_cast<int>(width));
    if (width == 1) CHECK(most == 1);
  }
}

TEST_CASE("runner: a spawn that fails is a failed job, not a crash") {
  test::TempDir tmp("runner-spawn");
  RunnerOptions o;
  o.executable = tmp.path() / "no-such-program";
  o.progress = nullptr;
  const auto r = run_jobs({job(tmp.path(), "ok", 1)}, o);
  REQUIRE(r.size() == 1);
  CHECK_FALSE(r[0].ok());
  // posix_spawn reports a missing program either at once or as exit 127.
  CHECK((r[0].error.find("cannot start") != std::string::npos || r[0].exit_code == 127));
}

TEST_CASE("runner: the progress line counts finished and failed runs") {
  test::TempDir tmp("runner-progress");
  RunnerOptions o;
  o.executable = write_worker(tmp.path());
  o.jobs = 2;
  o.label = "sweep";
  const auto log = tmp.path() / "progress.txt";
  o.progress = std::fopen(log.c_str(), "w");
  REQUIRE(o.progress);
  (void)run_jobs({job(tmp.path(), "ok", 1), job(tmp.path(), "fail", 2), job(tmp.path(), "ok", 3)}, o);
  std::fclose(o.progress);
  const std::string text = test::read_file(log);
  CHECK_THAT(text, Catch::StartsWith("sweep: 0/3 finished, 0 failed, 0 running, ETA --:--\n"));
  CHECK_THAT(text, Catch::Contains("sweep: 3/3 finished, 1 failed, 0 running, done in "));
}

TEST_CASE("runner: the default width is the number of cores") {
  CHECK(default_jobs() >= 1);
  CHECK(default_jobs() == std::max(1u, std::thread::hardware_concurrency()));
}
