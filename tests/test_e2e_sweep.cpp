// End-to-end: `arcmas sweep` and `arcmas collect` through the real CLI on
// the barn's scenarios: the plan recorded, every run equal to a direct
// `arcmas run`, a rerun that skips what is complete, a changed plan refused,
// shards that together equal one sweep, resume-skip after the sweep is
// killed, failure isolation, bad input before anything runs, and collect's
// statistics on a fixture checked by hand.
#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

// A campaign file in @p dir over the repository's scenarios (absolute paths
// work as relative ones do: they are joined to the campaign's folder).
fs::path write_campaign(const fs::path& dir, const std::string& body) {
  const fs::path p = dir / "campaign.yaml";
  write_file(p, body);
  return p;
}

std::string small_campaign(const std::string& seeds) {
  return fmt::format(
      "name: small\nscenarios: [{}]\narchitectures: [{}, {}]\nseeds: {}\nset: [duration=600]\n"
      "grid:\n  noise_T: [noise.T.sigma=0.1, noise.T.sigma=0.3]\n",
      scenario("case_iib").string(), scenario("arc").string(), scenario("rule_mas").string(), seeds);
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(read_file(p)); }

// Every run's metrics.json, by id.
std::map<std::string, std::string> all_metrics(const fs::path& out) {
  std::map<std::string, std::string> m;
  for (const auto& id : plan_run_ids(out)) m[id] = read_file(out / "runs" / id / "metrics.json");
  return m;
}

}  // namespace

TEST_CASE("sweep: every planned run, equal to a direct run, a rerun skips them, collect tabulates them") {
  TempDir tmp("e2e-sweep");
  const auto campaign = write_campaign(tmp.path(), small_campaign("{count: 2, campaign_seed: 9}"));
  const auto out = tmp.path() / "out";
  auto r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("sweep: 8/8 finished, 0 failed, 0 running, done in "));
  CHECK_THAT(r.output, Catch::Contains("runs/min"));
  CHECK_THAT(r.output, Catch::Contains("8 runs planned, 8 in this slice: 0 already complete, 8 run, 0 failed"));

  const auto plan = read_json(out / "campaign.json");
  REQUIRE(plan.at("runs").size() == 8);
  CHECK(plan.at("seeds").at("rule") == "derived");
  CHECK(plan.at("seeds").at("values").size() == 2);
  // Run 3 (from 0): arc, noise_T 0.3, the first seed.
  const auto& r3 = plan.at("runs").at(2);
  CHECK(r3.at("grid").at("noise_T") == "0.3");
  CHECK(r3.at("architecture") == scenario("arc").string());
  const std::string id = r3.at("id");
  const auto seed = r3.at("seed").get<std::uint64_t>();
  CHECK(seed == plan.at("seeds").at("values").at(0).get<std::uint64_t>());
  CHECK(read_json(out / "runs" / id / "manifest.json").at("status") == "complete");

  // The same run by hand: the same metrics to the byte.
  const auto direct = tmp.path() / "direct";
  auto d = run_cli(fmt::format("run {} {} -q --out {} --seed {} --set duration=600 --set noise.T.sigma=0.3",
                               scenario("case_iib").string(), scenario("arc").string(), direct.string(), seed));
  REQUIRE(d.exit_code == 0);
  CHECK(read_file(direct / "metrics.json") == read_file(out / "runs" / id / "metrics.json"));

  // A rerun runs nothing.
  const auto before = read_file(out / "runs" / id / "manifest.json");
  auto again = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(again.output);
  CHECK(again.exit_code == 0);
  CHECK_THAT(again.output, Catch::Contains("8 of 8 runs already complete, skipped"));
  CHECK_THAT(again.output, Catch::Contains("0 run, 0 failed"));
  CHECK(read_file(out / "runs" / id / "manifest.json") == before);

  // collect: one row per run with its keys and every metric.
  auto c = run_cli(fmt::format("collect {}", out.string()));
  INFO(c.output);
  REQUIRE(c.exit_code == 0);
  CHECK_THAT(c.output, Catch::Contains("8 runs, 8 complete, 4 groups"));
  const auto rows = read_csv(out / "runs.csv");
  REQUIRE(rows.size() == 9);
  const auto& h = rows[0];
  REQUIRE(h.size() > 7);
  CHECK(std::vector<std::string>(h.begin(), h.begin() + 7) ==
        std::vector<std::string>{"id", "scenario", "architecture", "seed", "noise_T", "status", "error"});
  CHECK(rows[3][0] == id);
  CHECK(rows[3][2] == "arc");
  CHECK(rows[3][3] == std::to_string(seed));
  CHECK(rows[3][4] == "0.3");
  CHECK(rows[3][5] == "complete");
  const auto metrics = read_metrics(out / "runs" / id);
  for (std::size_t k = 7; k < h.size(); ++k) CHECK(std::stod(rows[3][k]) == metrics.at(h[k]));
  // summary.csv: per (scenario, architecture, noise_T) and metric; the
  // mean of arc at 0.3 over the two seeds is that of runs 3 and 4.
  const auto s = read_csv(out / "summary.csv");
  CHECK(s[0] == std::vector<std::string>{"scenario", "architecture", "noise_T", "metric", "n", "mean", "sd", "min",
                                         "median", "max", "ci95_low", "ci95_high"});
  const auto other = read_metrics(out / "runs" / plan.at("runs").at(3).at("id").get<std::string>());
  bool found = false;
  for (const auto& row : s)
    if (row[1] == "arc" && row[2] == "0.3" && row[3] == "T_min") {
      found = true;
      CHECK(row[4] == "2");
      CHECK(std::stod(row[5]) == Approx((metrics.at("T_min") + other.at("T_min")) / 2));
    }
  CHECK(found);
  CHECK_THAT(read_file(out / "summary.md"), Catch::Contains("Every planned run completed."));

  // --by architecture pools the grid points: 2 groups of 4.
  auto by = run_cli(fmt::format("collect {} --by architecture", out.string()));
  CHECK_THAT(by.output, Catch::Contains("8 runs, 8 complete, 2 groups"));
  auto bad_by = run_cli(fmt::format("collect {} --by colour", out.string()));
  CHECK(bad_by.exit_code == 2);
  CHECK_THAT(bad_by.output, Catch::Contains("--by 'colour': not a key of this campaign"));

  // An edited campaign (a third seed) is refused before anything runs,
  // naming the first run that differs.
  write_campaign(tmp.path(), small_campaign("{count: 3, campaign_seed: 9}"));
  auto changed = run_cli(fmt::format("sweep {} --out {}", campaign.string(), out.string()));
  INFO(changed.output);
  CHECK(changed.exit_code == 2);
  CHECK_THAT(changed.output, Catch::Contains("the campaign's plan differs from the one recorded here, first at run 3"));
  CHECK_THAT(changed.output, Catch::Contains("recorded " + id));
  CHECK(read_file(out / "runs" / id / "manifest.json") == before);
}

TEST_CASE("sweep: --shard K/N slices together equal one sweep, byte for byte") {
  TempDir tmp("e2e-sweep-shard");
  const auto campaign = write_campaign(tmp.path(), small_campaign("[4, 5]"));
  const auto whole = tmp.path() / "whole";
  const auto sliced = tmp.path() / "sliced";
  REQUIRE(run_cli(fmt::format("-q sweep {} --out {} -j 2", campaign.string(), whole.string())).exit_code == 0);
  std::size_t total = 0;
  for (int k = 1; k <= 3; ++k) {
    auto r = run_cli(fmt::format("sweep {} --out {} -j 2 --shard {}/3", campaign.string(), sliced.string(), k));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const std::size_t expect = k < 3 ? 3 : 2;  // 8 runs: indices 0,3,6 / 1,4,7 / 2,5
    CHECK_THAT(r.output, Catch::Contains(fmt::format("8 runs planned, {} in this slice", expect)));
    total += expect;
  }
  CHECK(total == 8);
  CHECK(all_metrics(sliced) == all_metrics(whole));
  auto bad = run_cli(fmt::format("sweep {} --out {} --shard 4/3", campaign.string(), sliced.string()));
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Catch::Contains("--shard '4/3'"));
}

TEST_CASE("sweep: killed half-way, a rerun finishes the rest and runs nothing twice") {
  TempDir tmp("e2e-sweep-kill");
  // Six runs of the 4-day scenario (over a second each), two at a time; the
  // whole sweep's process group is killed once two runs are complete.
  const auto campaign = write_campaign(
      tmp.path(), fmt::format("name: kill\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2, 3, 4, 5, 6]\n",
                              scenario("mixed_4day").string(), scenario("arc").string()));
  const auto out = tmp.path() / "out";
  auto r = run_command(fmt::format(
      "setsid {} -q sweep {} --out {} -j 2 & pid=$!; n=0; "
      "while [ $(grep -l '\"status\": \"complete\"' {}/runs/*/manifest.json 2>/dev/null | wc -l) -lt 2 ] && "
      "[ $n -lt 1200 ]; do sleep 0.05; n=$((n+1)); done; kill -KILL -$pid; wait $pid; echo exit=$?",
      cli_path().string(), campaign.string(), out.string(), out.string()));
  INFO(r.output);
  CHECK_THAT(r.output, Catch::Contains("exit=137"));
  const auto ids = plan_run_ids(out);
  REQUIRE(ids.size() == 6);
  std::map<std::string, std::string> complete_before;
  std::size_t interrupted = 0;
  for (const auto& id : ids) {
    const fs::path m = out / "runs" / id / "manifest.json";
    if (!fs::exists(m)) continue;
    const auto j = read_json(m);
    if (j.at("status") == "complete") complete_before[id] = read_file(m);
    if (j.at("status") == "running") ++interrupted;
  }
  CHECK(complete_before.size() >= 2);
  CHECK(complete_before.size() < 6);
  WARN(fmt::format("killed with {} runs complete and {} running", complete_before.size(), interrupted));

  auto again = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(again.output);
  REQUIRE(again.exit_code == 0);
  const std::size_t left = 6 - complete_before.size();
  CHECK_THAT(again.output, Catch::Contains(fmt::format("{} already complete, {} run, 0 failed",
                                                       complete_before.size(), left)));
  // None executed twice: the complete ones were not touched; none lost: all complete.
  for (const auto& [id, text] : complete_before) CHECK(read_file(out / "runs" / id / "manifest.json") == text);
  for (const auto& id : ids) CHECK(read_json(out / "runs" / id / "manifest.json").at("status") == "complete");
  // And each finished run is the one a direct run gives.
  const auto direct = tmp.path() / "direct";
  REQUIRE(run_cli(fmt::format("run {} {} -q --out {} --seed 6", scenario("mixed_4day").string(),
                              scenario("arc").string(), direct.string()))
              .exit_code == 0);
  CHECK(read_file(direct / "metrics.json") == read_file(out / "runs" / ids[5] / "metrics.json"));
}

TEST_CASE("sweep: a run whose plugin fails is recorded, the others complete, collect lists it") {
  TempDir tmp("e2e-sweep-fail");
  // A cassette of another run's calls: valid, so validation passes, but it
  // holds no answer for seed 5's requests, so B fails at its first poll;
  // A does not use the backend.
  const auto rec = tmp.path() / "rec";
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set duration=120 --seed 1", scenario("case_iib").string(),
                              scenario("llm_mas_b").string(), rec.string()))
              .exit_code == 0);
  const auto campaign = write_campaign(
      tmp.path(),
      fmt::format("name: fail\nscenarios: [{}]\narchitectures: [{}, {}]\nseeds: [5, 6]\n"
                  "set: [duration=600, llm_backends.operator.plugin=replay, llm_backends.operator.cassette={}]\n",
                  scenario("case_iib").string(), scenario("arc").string(), scenario("llm_mas_b").string(),
                  (rec / "llm" / "calls.jsonl").string()));
  const auto out = tmp.path() / "out";
  auto r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("sweep: 4/4 finished, 2 failed"));
  CHECK_THAT(r.output, Catch::Contains("2 of 4 runs failed"));
  auto c = run_cli(fmt::format("collect {}", out.string()));
  INFO(c.output);
  REQUIRE(c.exit_code == 0);
  CHECK_THAT(c.output, Catch::Contains("4 runs, 2 complete, 2 groups"));
  const auto rows = read_csv(out / "runs.csv");
  REQUIRE(rows.size() == 5);
  CHECK(rows[1][4] == "complete");
  CHECK(rows[3][4] == "failed");
  CHECK_THAT(rows[3][5], Catch::Contains("no recorded answer"));
  const std::string md = read_file(out / "summary.md");
  CHECK_THAT(md, Catch::Contains("## Not averaged"));
  CHECK_THAT(md, Catch::Contains("| " + rows[3][0] + " | case_iib | llm_mas_b | 5 | failed |"));
  // B's groups have n = 0; A's n = 2.
  for (const auto& row : read_csv(out / "summary.csv"))
    if (row[2] == "T_min") CHECK(row[3] == (row[1] == "arc" ? "2" : "0"));
  // A rerun retries only the failed runs.
  auto again = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  CHECK_THAT(again.output, Catch::Contains("2 already complete, 2 run, 2 failed"));
}

TEST_CASE("sweep: bad input ends with one located line and exit 2 before any run") {
  TempDir tmp("e2e-sweep-bad");
  const auto out = tmp.path() / "out";
  const auto bad = write_campaign(tmp.path(), "name: b\nscenarios: [nope.yaml]\narchitectures: [x.yaml]\nseeds: [1]\n");
  auto r = run_cli(fmt::format("sweep {} --out {}", bad.string(), out.string()));
  CHECK(r.exit_code == 2);
  CHECK(r.output == fmt::format("error: {}:2:13: scenarios[0]: no such file: {}\n", bad.string(),
                                (tmp.path() / "nope.yaml").string()));
  CHECK_FALSE(fs::exists(out));
  // A grid point that the run schema refuses is caught before the first run.
  write_campaign(tmp.path(), fmt::format("name: b\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\n"
                                         "grid:\n  d: [duration=600, duration=-5]\n",
                                         scenario("case_iib").string(), scenario("arc").string()));
  auto g = run_cli(fmt::format("sweep {} --out {}", bad.string(), out.string()));
  INFO(g.output);
  CHECK(g.exit_code == 2);
  CHECK_THAT(g.output, Catch::StartsWith("error: --set duration=-5"));
  CHECK(std::count(g.output.begin(), g.output.end(), '\n') == 1);
  CHECK((!fs::exists(out / "runs") || fs::is_empty(out / "runs")));
}

TEST_CASE("validate checks a campaign as sweep does before its first run, and runs nothing") {
  TempDir tmp("e2e-validate-campaign");
  // It said "not a scenario or an architecture".
  const auto good = write_campaign(tmp.path(), small_campaign("{count: 2, campaign_seed: 9}"));
  auto r = run_cli("validate " + good.string());
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains(good.string() + ": ok (a campaign of 8 runs; its 4 combinations"));
  // The same located line as sweep, for a grid point the run schema refuses.
  write_campaign(tmp.path(), fmt::format("name: b\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\n"
                                         "grid:\n  d: [duration=600, duration=-5]\n",
                                         scenario("case_iib").string(), scenario("arc").string()));
  const auto out = tmp.path() / "out";
  const auto v = run_cli("validate " + good.string());
  const auto s = run_cli(fmt::format("sweep {} --out {}", good.string(), out.string()));
  INFO(v.output);
  CHECK(v.exit_code == 2);
  CHECK(s.exit_code == 2);
  CHECK_THAT(v.output, Catch::StartsWith("error: --set duration=-5"));
  CHECK(v.output == s.output);
  // The shipped campaign is valid.
  const auto shipped = source_dir() / "scenarios" / "cowbarn" / "campaigns" / "case_iib_seeds.yaml";
  const auto c = run_cli("validate " + shipped.string());
  INFO(c.output);
  CHECK(c.exit_code == 0);
  CHECK_THAT(c.output, Catch::Contains("a campaign of 144 runs"));
}

TEST_CASE("sweep --emit-slurm: an array job whose task K runs --shard K/N, and the GNU parallel line") {
  TempDir tmp("e2e-sweep-slurm-script");
  const auto campaign = write_campaign(tmp.path(), small_campaign("[1]"));
  const auto out = tmp.path() / "out";
  auto r = run_cli(fmt::format(
      "sweep {} --out {} --emit-slurm --partition debug --time 00:10:00 --array-max 2 "
      "--tasks 3",
      campaign.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string s = read_file(out / "slurm" / "sweep.sbatch");
  CHECK_THAT(s, Catch::StartsWith("#!/bin/bash\n"));
  CHECK_THAT(s, Catch::Contains("#SBATCH --array=1-3%2\n"));
  CHECK_THAT(s, Catch::Contains("#SBATCH --partition=debug\n"));
  CHECK_THAT(s, Catch::Contains("#SBATCH --time=00:10:00\n"));
  CHECK_THAT(s, Catch::Contains(fmt::format("sweep {} --out {} --jobs 1 --shard \"$SLURM_ARRAY_TASK_ID\"/3",
                                            campaign.string(), out.string())));
  CHECK_THAT(read_file(out / "slurm" / "parallel.sh"), Catch::Contains("seq 1 3 | arcmas_bin="));
  CHECK(fs::exists(out / "campaign.json"));
}

namespace {

// Quoted for the shell the test's commands run in.
std::string q(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// An output folder whose name a shell, GNU parallel or sbatch would read as
// more than a name if the scripts wrote it unquoted: a space, quotes, a
// command substitution in both spellings, GNU parallel's replacement strings
// (one of them Perl code), a glob, and sbatch's % and # (a filename pattern's
// replacement symbol and the start of a comment).
const std::string kHostileName =
    "o 'q' $(touch pwned1) `touch pwned2` %a %% #h \"d\" {} {= system('touch pwned3') =} *";

std::string two_runs() {
  return fmt::format("name: hostile\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2]\nset: [duration=600]\n",
                     scenario("case_iib").string(), scenario("arc").string());
}

// Nothing the hostile name holds ran, and nothing was written beside it.
void check_nothing_injected(const fs::path& dir) {
  for (const char* f : {"pwned1", "pwned2", "pwned3"}) CHECK_FALSE(fs::exists(dir / f));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"campaign.yaml", kHostileName});
}

}  // namespace

TEST_CASE("sweep --emit-slurm: a hostile --out is one word of every script, and the array's tasks run as written") {
  TempDir tmp("e2e-sweep-hostile-out");
  const auto campaign = write_campaign(tmp.path(), two_runs());
  const fs::path out = tmp.path() / kHostileName;
  auto r = run_cli(fmt::format("-q sweep {} --out {} --emit-slurm", q(campaign.string()), q(out.string())));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const fs::path sbatch = out / "slurm" / "sweep.sbatch", parallel = out / "slurm" / "parallel.sh";
  CHECK(run_command("bash -n " + q(sbatch.string())).exit_code == 0);
  CHECK(run_command("sh -n " + q(parallel.string())).exit_code == 0);
  // sbatch reads #SBATCH lines itself: "..." groups, \ takes the next
  // character; in the filename pattern %% is a %.
  const std::string script = read_file(sbatch);
  std::string pattern;
  for (char c : (out / "slurm").string()) pattern += c == '%' ? std::string("%%") : std::string(1, c);
  std::string value;
  for (char c : pattern + "/task-%a.out") value += (c == '"' || c == '\\' || c == '#' ? "\\" : "") + std::string(1, c);
  CHECK_THAT(script, Catch::Contains("\n#SBATCH --output=\"" + value + "\"\n"));
  // The batch script's commands, as a task runs them (Slurm runs it with
  // bash and SLURM_ARRAY_TASK_ID set), in a folder where an injected
  // command would leave its mark.
  for (int k = 1; k <= 2; ++k) {
    auto task = run_command(fmt::format("cd {} && SLURM_ARRAY_TASK_ID={} bash {} 2>&1", q(tmp.path().string()), k,
                                        q(sbatch.string())));
    INFO(task.output);
    CHECK(task.exit_code == 0);
    CHECK_THAT(task.output, Catch::Contains("2 runs planned, 1 in this slice: 0 already complete, 1 run, 0 failed"));
  }
  auto c = run_cli("collect " + q(out.string()));
  INFO(c.output);
  CHECK_THAT(c.output, Catch::Contains("2 runs, 2 complete"));
  check_nothing_injected(tmp.path());
}

TEST_CASE("sweep --emit-slurm: parallel.sh runs both slices into a hostile --out with GNU parallel") {
  if (run_command("command -v parallel >/dev/null 2>&1 && parallel --version 2>/dev/null | grep -q 'GNU parallel'")
          .exit_code != 0) {
    skip_test("GNU parallel is not installed here (tools/install-deps.sh --tests installs it)");
    return;
  }
  TempDir tmp("e2e-sweep-hostile-parallel");
  const auto campaign = write_campaign(tmp.path(), two_runs());
  const fs::path out = tmp.path() / kHostileName;
  auto r = run_cli(fmt::format("-q sweep {} --out {} --emit-slurm", q(campaign.string()), q(out.string())));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto p = run_command(fmt::format("cd {} && sh {} 2>&1 </dev/null", q(tmp.path().string()),
                                   q((out / "slurm" / "parallel.sh").string())));
  INFO(p.output);
  CHECK(p.exit_code == 0);
  CHECK_THAT(p.output, Catch::Contains("2 runs planned, 1 in this slice"));
  auto c = run_cli("collect " + q(out.string()));
  INFO(c.output);
  CHECK_THAT(c.output, Catch::Contains("2 runs, 2 complete"));
  check_nothing_injected(tmp.path());
}

TEST_CASE("sweep --emit-slurm: an --out with a newline or a control character is refused before anything is written") {
  TempDir tmp("e2e-sweep-newline-out");
  const auto campaign = write_campaign(tmp.path(), two_runs());
  for (const std::string& bad : {std::string("o\ntouch pwned1 #"), std::string("o\x1b[2J"), std::string("o\rx")}) {
    const fs::path out = tmp.path() / bad;
    auto r = run_cli(fmt::format("-q sweep {} --out {} --emit-slurm 2>&1", q(campaign.string()), q(out.string())));
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::StartsWith("error: --out: '"));
    CHECK_THAT(r.output, Catch::Contains("; a path written into slurm/sweep.sbatch and slurm/parallel.sh may hold no "
                                         "control character\n"));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(tmp.path())) names.push_back(e.path().filename().string());
  CHECK(names == std::vector<std::string>{"campaign.yaml"});
}

TEST_CASE("collect: statistics on a fixture, by hand") {
  TempDir tmp("e2e-collect");
  const fs::path dir = tmp.path();
  // Two groups: arch a with three runs (x = 1, 2, 6) and one failed run, arch b with one run.
  nlohmann::json runs = nlohmann::json::array();
  auto add = [&](const std::string& id, const std::string& arch, int seed, const char* status, double x) {
    runs.push_back({{"id", id}, {"scenario", "s.yaml"}, {"architecture", arch}, {"seed", seed}, {"grid", nlohmann::json::object()}, {"dir", "runs/" + id}});
    nlohmann::json m = {{"status", status}, {"plugins", nlohmann::json::array()}, {"config", nlohmann::json::object()}};
    if (std::string(status) == "failed") m["error"] = "plugin 'p' failed, on purpose";
    write_file(dir / "runs" / id / "manifest.json", m.dump());
    if (std::string(status) == "complete")
      write_file(dir / "runs" / id / "metrics.json", nlohmann::json({{"x", x}, {"y", 2 * x}}).dump());
  };
  add("r1", "a.yaml", 1, "complete", 1);
  add("r2", "a.yaml", 2, "complete", 2);
  add("r3", "a.yaml", 3, "complete", 6);
  add("r4", "a.yaml", 4, "failed", 1000);
  add("r5", "b.yaml", 1, "complete", 4);
  runs.push_back({{"id", "r6"}, {"scenario", "s.yaml"}, {"architecture", "b.yaml"}, {"seed", 2}, {"grid", nlohmann::json::object()}, {"dir", "runs/r6"}});
  write_file(dir / "campaign.json",
             nlohmann::json({{"campaign", "fixture"}, {"grid", nlohmann::json::array()}, {"runs", runs}}).dump());
  auto r = run_cli(fmt::format("collect {}", dir.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("6 runs, 4 complete, 2 groups"));
  const auto s = read_csv(dir / "summary.csv");
  REQUIRE(s.size() == 5);
  // a, x: 1, 2, 6: mean 3, sd sqrt(((-2)^2 + (-1)^2 + 3^2) / 2) = sqrt(7),
  // half-width t(0.975, 2) sqrt(7) / sqrt(3) = 4.302652729749464 * 1.5275252316519468.
  CHECK(s[1] == std::vector<std::string>{"s", "a", "x", "3", "3", fmt::format("{}", std::sqrt(7.0)), "1", "2", "6",
                                         s[1][9], s[1][10]});
  const double half = 4.302652729749464 * std::sqrt(7.0) / std::sqrt(3.0);
  CHECK(std::stod(s[1][9]) == Approx(3 - half).epsilon(1e-12));
  CHECK(std::stod(s[1][10]) == Approx(3 + half).epsilon(1e-12));
  CHECK(std::stod(s[1][10]) == Approx(9.572411).epsilon(1e-6));
  // Metric by metric, the groups in plan order: a then b for x, then for y.
  CHECK(s[3][2] == "y");
  CHECK(s[3][4] == "6");
  // b: one run, no sd or interval.
  CHECK(s[2] == std::vector<std::string>{"s", "b", "x", "1", "4", "", "4", "4", "4", "", ""});
  const auto rows = read_csv(dir / "runs.csv");
  REQUIRE(rows.size() == 7);
  CHECK(rows[4] == std::vector<std::string>{"r4", "s", "a", "4", "failed", "plugin 'p' failed, on purpose", "", ""});
  CHECK(rows[6] == std::vector<std::string>{"r6", "s", "b", "2", "not run", "", "", ""});
  const std::string md = read_file(dir / "summary.md");
  CHECK_THAT(md, Catch::Contains("| s | a | 3 | 3 | 2.646 | 1 | 2 | 6 | [-3.572, 9.572] |"));
  CHECK_THAT(md, Catch::Contains("| r4 | s | a | 4 | failed | plugin 'p' failed, on purpose |"));
  CHECK_THAT(md, Catch::Contains("| r6 | s | b | 2 | not run |  |"));
  // report.html: one box plot per metric, a box per group with a run, the failed runs listed.
  const std::string html = read_file(dir / "report.html");
  CHECK(std::count(html.begin(), html.end(), '\n') > 10);
  std::size_t svgs = 0, rects = 0, dots = 0;
  for (std::size_t at = 0; (at = html.find("<svg ", at)) != std::string::npos; ++at) ++svgs;
  for (std::size_t at = 0; (at = html.find("<rect ", at)) != std::string::npos; ++at) ++rects;
  for (std::size_t at = 0; (at = html.find("<circle ", at)) != std::string::npos; ++at) ++dots;
  CHECK(svgs == 2);
  CHECK(rects == 4);
  CHECK(dots == 8);  // 3 + 1 runs, two metrics
  CHECK_THAT(html, Catch::Contains("<li>r4 (s with a, seed 4): failed plugin &#39;p&#39;") ||
                       Catch::Contains("<li>r4 (s with a, seed 4): failed plugin 'p' failed, on purpose</li>"));
  auto none = run_cli(fmt::format("collect {}", (dir / "runs").string()));
  CHECK(none.exit_code == 2);
  CHECK_THAT(none.output, Catch::Contains("no readable campaign plan"));
}

TEST_CASE("collect: a metric named with a comma, a quote or < is one quoted column of runs.csv and summary.csv") {
  TempDir tmp("e2e-collect-names");
  const fs::path dir = tmp.path();
  const std::vector<std::string> names = {"a,b", "say \"hi\"", "x<y", "plain"};
  nlohmann::json metrics = nlohmann::json::object();
  for (std::size_t i = 0; i < names.size(); ++i) metrics[names[i]] = static_cast<double>(i + 1);
  nlohmann::json runs = nlohmann::json::array();
  runs.push_back({{"id", "r1"}, {"scenario", "s.yaml"}, {"architecture", "a.yaml"}, {"seed", 1},
                  {"grid", nlohmann::json::object()}, {"dir", "runs/r1"}});
  write_file(dir / "runs" / "r1" / "manifest.json",
             nlohmann::json({{"status", "complete"}, {"plugins", nlohmann::json::array()},
                             {"config", nlohmann::json::object()}})
                 .dump());
  write_file(dir / "runs" / "r1" / "metrics.json", metrics.dump());
  write_file(dir / "campaign.json",
             nlohmann::json({{"campaign", "fixture"}, {"grid", nlohmann::json::array()}, {"runs", runs},
                             {"report", names}})
                 .dump());
  auto r = run_cli(fmt::format("collect {}", dir.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string csv = read_file(dir / "runs.csv");
  CHECK_THAT(csv, Catch::StartsWith("id,scenario,architecture,seed,status,error,\"a,b\",\"say \"\"hi\"\"\",x<y,plain\n"));
  const auto rows = read_csv(dir / "runs.csv");
  REQUIRE(rows.size() == 2);
  CHECK(rows[0] == std::vector<std::string>{"id", "scenario", "architecture", "seed", "status", "error", "a,b",
                                            "say \"hi\"", "x<y", "plain"});
  CHECK(rows[1] == std::vector<std::string>{"r1", "s", "a", "1", "complete", "", "1", "2", "3", "4"});
  const auto s = read_csv(dir / "summary.csv");
  REQUIRE(s.size() == 5);
  for (std::size_t i = 0; i < s.size(); ++i) CHECK(s[i].size() == 11);
  CHECK(s[1][2] == "a,b");
  CHECK(s[2][2] == "say \"hi\"");
}

TEST_CASE("sweep then collect: an edited report list is what the next collect summarizes") {
  TempDir tmp("e2e-sweep-report-edit");
  const std::string body = fmt::format("name: edit\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\nset: [duration=600]\n",
                                       scenario("case_iib").string(), scenario("arc").string());
  const auto campaign = write_campaign(tmp.path(), body + "report: [T_min]\n");
  const auto out = tmp.path() / "out";
  REQUIRE(run_cli(fmt::format("-q sweep {} --out {}", campaign.string(), out.string())).exit_code == 0);
  REQUIRE(run_cli(fmt::format("collect {}", out.string())).exit_code == 0);
  CHECK(read_csv(out / "runs.csv")[0] ==
        std::vector<std::string>{"id", "scenario", "architecture", "seed", "status", "error", "T_min"});
  write_campaign(tmp.path(), body + "report: [heater_kWh, T_min]\nfigures: [heater_kWh]\n");
  auto again = run_cli(fmt::format("sweep {} --out {}", campaign.string(), out.string()));
  INFO(again.output);
  REQUIRE(again.exit_code == 0);
  CHECK_THAT(again.output, Catch::Contains("1 already complete, 0 run"));
  CHECK_THAT(again.output, Catch::Contains("campaign.json: report and figures lists updated from"));
  REQUIRE(run_cli(fmt::format("collect {}", out.string())).exit_code == 0);
  CHECK(read_csv(out / "runs.csv")[0] ==
        std::vector<std::string>{"id", "scenario", "architecture", "seed", "status", "error", "heater_kWh", "T_min"});
  const std::string html = read_file(out / "report.html");
  std::size_t svgs = 0;
  for (std::size_t at = 0; (at = html.find("<svg ", at)) != std::string::npos; ++at) ++svgs;
  CHECK(svgs == 1);
  // A third sweep with the same lists leaves campaign.json as it is.
  auto third = run_cli(fmt::format("sweep {} --out {}", campaign.string(), out.string()));
  CHECK(third.exit_code == 0);
  CHECK(third.output.find("lists updated") == std::string::npos);
}

namespace {

// A file's bytes and its last write time: a file written again, even with
// the same bytes, has another.
std::pair<std::string, fs::file_time_type> stamp(const fs::path& p) {
  return {read_file(p), fs::last_write_time(p)};
}

}  // namespace

TEST_CASE("collect --by writes its files beside the plain ones, and neither collect touches the other's") {
  TempDir tmp("e2e-collect-by");
  const auto campaign = write_campaign(tmp.path(), small_campaign("[1]"));
  const auto out = tmp.path() / "out";
  REQUIRE(run_cli(fmt::format("-q sweep {} --out {} -j 2", campaign.string(), out.string())).exit_code == 0);
  const std::vector<std::string> plain = {"runs.csv", "summary.csv", "summary.md", "report.html"};
  const std::vector<std::string> by_arch = {"runs-by-architecture.csv", "summary-by-architecture.csv",
                                            "summary-by-architecture.md", "report-by-architecture.html"};
  auto c = run_cli(fmt::format("collect {}", out.string()));
  INFO(c.output);
  REQUIRE(c.exit_code == 0);
  CHECK_THAT(c.output, Catch::Contains("4 runs, 4 complete, 4 groups"));
  std::map<std::string, std::pair<std::string, fs::file_time_type>> before;
  for (const auto& f : plain) before[f] = stamp(out / f);
  for (const auto& f : by_arch) CHECK_FALSE(fs::exists(out / f));

  auto by = run_cli(fmt::format("collect {} --by architecture", out.string()));
  INFO(by.output);
  REQUIRE(by.exit_code == 0);
  CHECK_THAT(by.output, Catch::Contains("4 runs, 4 complete, 2 groups"));
  for (const auto& f : plain) {
    INFO(f);
    CHECK(stamp(out / f) == before[f]);
  }
  // The by-files say what they hold and name each other.
  for (const auto& f : by_arch) {
    INFO(f);
    REQUIRE(fs::exists(out / f));
    CHECK_THAT(by.output, Catch::Contains((out / f).string() + "\n"));
  }
  CHECK_THAT(read_file(out / "summary-by-architecture.md"), Catch::Contains("Per group (architecture):"));
  CHECK_THAT(read_file(out / "summary.md"), Catch::Contains("Per group (scenario, architecture, noise_T):"));
  const auto s = read_csv(out / "summary-by-architecture.csv");
  REQUIRE_FALSE(s.empty());
  CHECK(s[0][0] == "architecture");
  CHECK(s[0][1] == "metric");
  CHECK(read_file(out / "runs-by-architecture.csv") == before["runs.csv"].first);
  CHECK_THAT(read_file(out / "report-by-architecture.html"),
             Catch::Contains("Numbers: summary-by-architecture.csv and summary-by-architecture.md beside this page; "
                             "every run: runs-by-architecture.csv."));

  // A plain collect afterwards leaves the by-files alone.
  std::map<std::string, std::pair<std::string, fs::file_time_type>> by_before;
  for (const auto& f : by_arch) by_before[f] = stamp(out / f);
  REQUIRE(run_cli(fmt::format("collect {}", out.string())).exit_code == 0);
  for (const auto& f : by_arch) {
    INFO(f);
    CHECK(stamp(out / f) == by_before[f]);
  }
  CHECK(read_file(out / "summary.md") == before["summary.md"].first);
  // Two keys, in the order given, joined by '-'.
  REQUIRE(run_cli(fmt::format("collect {} --by noise_T,architecture", out.string())).exit_code == 0);
  CHECK_THAT(read_file(out / "summary-by-noise_T-architecture.md"), Catch::Contains("Per group (noise_T, architecture):"));
  for (const auto& f : by_arch) CHECK(stamp(out / f) == by_before[f]);
}

TEST_CASE("collect --by: a key that is not a plain name is made one for the file names") {
  TempDir tmp("e2e-collect-by-name");
  const fs::path dir = tmp.path();
  // A hand-edited plan whose grid axis holds a slash, a space and a dot.
  const std::string axis = "dose/ml x.y";
  nlohmann::json runs = nlohmann::json::array();
  runs.push_back({{"id", "r1"}, {"scenario", "s.yaml"}, {"architecture", "a.yaml"}, {"seed", 1},
                  {"grid", {{axis, "low"}}}, {"dir", "runs/r1"}});
  write_file(dir / "runs" / "r1" / "manifest.json",
             nlohmann::json({{"status", "complete"}, {"plugins", nlohmann::json::array()},
                             {"config", nlohmann::json::object()}})
                 .dump());
  write_file(dir / "runs" / "r1" / "metrics.json", nlohmann::json({{"x", 1.0}}).dump());
  write_file(dir / "campaign.json", nlohmann::json({{"campaign", "fixture"},
                                                    {"grid", nlohmann::json::array({{{"name", axis}}})},
                                                    {"runs", runs}})
                                        .dump());
  auto r = run_cli(fmt::format("collect {} --by {}", dir.string(), q(axis + ",seed")));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* f : {"runs-by-dose_ml_x_y-seed.csv", "summary-by-dose_ml_x_y-seed.csv",
                        "summary-by-dose_ml_x_y-seed.md", "report-by-dose_ml_x_y-seed.html"}) {
    INFO(f);
    CHECK(fs::exists(dir / f));
  }
  CHECK_FALSE(fs::exists(dir / "summary.md"));
  CHECK_FALSE(fs::exists(dir / "summary-by-dose"));  // no folder from the slash
  CHECK(read_csv(dir / "summary-by-dose_ml_x_y-seed.csv")[0][0] == axis);
}
