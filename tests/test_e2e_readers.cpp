// The readers of run and sweep directories (replay, resume, diff, plot,
// collect, sweep): what they read is checked before they use it. A manifest
// or campaign.json of another shape, a run id that leaves the campaign, a
// damaged or cut compressed file, a log line that does not parse: exit 2
// and one line naming the file. And diff compares every log it names.
#include <catch2/catch.hpp>

#include <sys/mount.h>

#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

fs::path recorded_run(const fs::path& dir, const std::string& arch, const std::string& extra = "") {
  const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=120 {}", scenario("case_iib").string(),
                                     scenario(arch).string(), dir.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return dir;
}

void edit_json(const fs::path& file, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = nlohmann::json::parse(read_file(file));
  edit(j);
  write_file(file, j.dump(2));
}

/** A complete run made to look killed: "running", no metrics.json. */
void as_killed(const fs::path& run) {
  edit_json(run / "manifest.json", [](nlohmann::json& m) { m["status"] = "running"; });
  fs::remove(run / "metrics.json");
}

/** Exit 2 and one error line holding @p what (an emulated backend's warning aside). */
void require_one_error(const CommandResult& r, const std::string& what) {
  INFO(r.output);
  CHECK(r.exit_code == 2);
  std::vector<std::string> errors;
  std::istringstream in(r.output);
  for (std::string l; std::getline(in, l);)
    if (l.rfind("[warning] emulated: ", 0) != 0) errors.push_back(l);
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::StartsWith("error: ") && Catch::Contains(what));
}

/** A finished sweep of two 60 s runs of @p arch into @p out. */
fs::path small_sweep(const fs::path& dir, const fs::path& out, const std::string& arch = "arc",
                     const std::string& set = "") {
  write_file(dir / "campaign.yaml",
             fmt::format("name: small\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2]\nset: [duration=60{}]\n",
                         scenario("case_iib").string(), scenario(arch).string(), set));
  const auto r = run_cli(fmt::format("sweep {} --out {} -q -j 1", (dir / "campaign.yaml").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return dir / "campaign.yaml";
}

std::string first_run_id(const fs::path& sweep) {
  return nlohmann::json::parse(read_file(sweep / "campaign.json")).at("runs").at(0).at("id").get<std::string>();
}

/** @p bytes with one byte in the middle inverted. */
std::string flipped(std::string bytes) {
  REQUIRE(bytes.size() > 200);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0xff);
  return bytes;
}

}  // namespace

TEST_CASE("replay and resume refuse a manifest whose seed, inputs, initial_state or wall is of another type") {
  TempDir tmp("readers-manifest");
  const auto good = recorded_run(tmp.path() / "good", "arc");
  struct Case {
    std::string name, what;
    std::function<void(nlohmann::json&)> edit;
  };
  // Each was replayed and resumed with exit 0 (wall: resume ended with the
  // library's type error, exit 1).
  const std::vector<Case> cases = {
      {"seed", "seed: expected integer, got \"eleven\"", [](nlohmann::json& m) { m["seed"] = "eleven"; }},
      {"inputs", "inputs: expected array, got 5", [](nlohmann::json& m) { m["inputs"] = 5; }},
      {"input", "inputs[0].sha256: expected string, got 7", [](nlohmann::json& m) { m["inputs"][0]["sha256"] = 7; }},
      {"initial_state", "initial_state: expected object, got [1]", [](nlohmann::json& m) { m["initial_state"] = {1}; }},
      {"state", "initial_state.T: expected number, got \"warm\"",
       [](nlohmann::json& m) { m["initial_state"]["T"] = "warm"; }},
      {"wall", "wall: expected object, got \"x\"", [](nlohmann::json& m) { m["wall"] = "x"; }},
      {"elapsed", "wall.elapsed_s: expected number, got \"1\"", [](nlohmann::json& m) { m["wall"]["elapsed_s"] = "1"; }},
  };
  for (const auto& c : cases) {
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    as_killed(dir);
    edit_json(dir / "manifest.json", c.edit);
    const std::string before = read_file(dir / "manifest.json");
    for (const char* cmd : {"replay", "resume"}) {
      INFO(c.name << " " << cmd);
      const auto r = run_cli(fmt::format("{} {} -q", cmd, dir.string()));
      require_one_error(r, (dir / "manifest.json").string() + ": " + c.what);
      CHECK(read_file(dir / "manifest.json") == before);
      CHECK_FALSE(fs::exists(tmp.path() / (c.name + "-replay")));
      CHECK_FALSE(fs::exists(dir / "metrics.json"));
    }
  }
}

TEST_CASE("diff, plot, collect and sweep's skip check refuse a run manifest its schema refuses") {
  TempDir tmp("readers-manifest-others");
  const auto sweep = tmp.path() / "sweep";
  const auto campaign = small_sweep(tmp.path(), sweep);
  const auto run = sweep / "runs" / first_run_id(sweep);
  const auto good = sweep / "runs" / nlohmann::json::parse(read_file(sweep / "campaign.json"))["runs"][1]["id"].get<std::string>();
  edit_json(run / "manifest.json", [](nlohmann::json& m) { m["seed"] = "eleven"; });
  const std::string what = (run / "manifest.json").string() + ": seed: expected integer, got \"eleven\"";
  // Each read past it with exit 0; sweep skipped the run as complete.
  require_one_error(run_cli(fmt::format("diff {} {}", run.string(), good.string())), what);
  require_one_error(run_cli(fmt::format("diff {} {}", good.string(), run.string())), what);
  require_one_error(run_cli(fmt::format("plot {} -o {}", run.string(), (tmp.path() / "fig").string())), what);
  CHECK_FALSE(fs::exists(tmp.path() / "fig"));
  require_one_error(run_cli("collect -q " + sweep.string()), what);
  CHECK_FALSE(fs::exists(sweep / "runs.csv"));
  require_one_error(run_cli(fmt::format("sweep {} --out {} -q -j 1", campaign.string(), sweep.string())), what);
}

TEST_CASE("a campaign.json of another shape is named with its member by sweep and collect") {
  TempDir tmp("readers-plan");
  const auto good = tmp.path() / "good";
  const auto campaign = small_sweep(tmp.path(), good);
  struct Case {
    std::string name, what;
    std::function<void(nlohmann::json&)> edit;
  };
  // sweep said "campaign.yaml: [json.exception.type_error.305] ..." (the
  // campaign file, not the plan, and the library's words), or went on.
  const std::vector<Case> cases = {
      {"runs", "runs: expected array, got 5", [](nlohmann::json& p) { p["runs"] = 5; }},
      {"entry", "runs[1]: expected object, got 5", [](nlohmann::json& p) { p["runs"][1] = 5; }},
      {"seed", "runs[0].seed: expected integer, got \"x\"", [](nlohmann::json& p) { p["runs"][0]["seed"] = "x"; }},
      {"grid", "grid: expected array, got 5", [](nlohmann::json& p) { p["grid"] = 5; }},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    edit_json(dir / "campaign.json", c.edit);
    const std::string what = (dir / "campaign.json").string() + ": " + c.what;
    const auto r = run_cli(fmt::format("sweep {} --out {} -q -j 1", campaign.string(), dir.string()));
    require_one_error(r, what);
    CHECK_THAT(r.output, !Catch::Contains("json.exception") && !Catch::Contains(campaign.string()));
    require_one_error(run_cli("collect -q " + dir.string()), what);
    CHECK_FALSE(fs::exists(dir / "runs.csv"));
  }
}

TEST_CASE("collect refuses a run id or folder in campaign.json that would leave the campaign") {
  TempDir tmp("readers-run-id");
  const auto good = tmp.path() / "good";
  small_sweep(tmp.path(), good);
  const std::string id = first_run_id(good);
  // A complete run outside the campaign, where each of these ids points:
  // collect reported it as one of the campaign's runs.
  const auto outside = tmp.path() / "outside";
  fs::copy(good / "runs" / id, outside, fs::copy_options::recursive);
  struct Case {
    std::string name, key;
    nlohmann::json id, dir;
  };
  const std::vector<Case> cases = {
      {"climbs", "runs[0].id", "../../outside", nullptr},
      {"absolute", "runs[0].id", outside.string(), nullptr},
      {"separator", "runs[0].id", "x/../../../outside", nullptr},
      {"control", "runs[0].id", "out\x01side", nullptr},
      {"dots", "runs[0].id", "..", nullptr},
      {"dir", "runs[0].dir", id, "../outside"},
      {"absolute-dir", "runs[0].dir", id, outside.string()},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const auto dir = tmp.path() / c.name;
    fs::copy(good, dir, fs::copy_options::recursive);
    edit_json(dir / "campaign.json", [&](nlohmann::json& p) {
      p["runs"][0]["id"] = c.id;
      if (!c.dir.is_null()) p["runs"][0]["dir"] = c.dir;
    });
    const auto r = run_cli("collect -q " + dir.string());
    require_one_error(r, (dir / "campaign.json").string() + ": " + c.key + ": expected ");
    CHECK_FALSE(fs::exists(dir / "runs.csv"));
  }
}

TEST_CASE("a damaged orchestrator log or cassette is refused by diff, plot, replay, resume and collect") {
  TempDir tmp("readers-damaged");
  for (const std::string codec : {"zstd", "gzip"}) {
    const std::string suffix = codec == "zstd" ? ".zst" : ".gz";
    const auto good = recorded_run(tmp.path() / ("good-" + codec), "llm_mas_b",
                                   "--set duration=3600 --set outputs.compression=" + codec);
    for (const std::string file : {"orchestrator.jsonl", "llm/calls.jsonl"}) {
      INFO(codec << " " << file);
      const std::string name = file + suffix;
      const auto bad = tmp.path() / fmt::format("bad-{}-{}", codec, fs::path(file).stem().string());
      fs::copy(good, bad, fs::copy_options::recursive);
      write_file(bad / name, flipped(read_file(good / name)));
      const std::string what = (bad / name).string() + ": byte ";
      // diff and plot exited 0: neither read these files.
      require_one_error(run_cli(fmt::format("diff {} {}", bad.string(), good.string())), what);
      require_one_error(run_cli(fmt::format("diff {} {}", good.string(), bad.string())), what);
      const auto fig = tmp.path() / "fig";
      require_one_error(run_cli(fmt::format("plot {} -o {}", bad.string(), fig.string())), what);
      CHECK_FALSE(fs::exists(fig));
      const auto again = tmp.path() / "again";
      require_one_error(run_cli(fmt::format("replay {} --out {} -q", bad.string(), again.string())), what);
      CHECK_FALSE(fs::exists(again));
      as_killed(bad);
      const auto before = read_tree(bad);
      require_one_error(run_cli("resume -q " + bad.string()), what);
      CHECK(read_tree(bad) == before);
    }
  }
  // collect read only the manifests and metrics: a damaged log passed.
  const auto sweep = tmp.path() / "sweep";
  small_sweep(tmp.path(), sweep, "arc_mas", ", outputs.compression=zstd");
  const auto cut = tmp.path() / "sweep-cut";
  fs::copy(sweep, cut, fs::copy_options::recursive);
  const auto log = sweep / "runs" / first_run_id(sweep) / "orchestrator.jsonl.zst";
  write_file(log, flipped(read_file(log)));
  require_one_error(run_cli("collect -q " + sweep.string()), log.string() + ": byte ");
  CHECK_FALSE(fs::exists(sweep / "runs.csv"));
  // A complete run's file cut short after the run: collect took the run
  // as complete.
  const auto trajectory = cut / "runs" / first_run_id(cut) / "trajectory.csv.zst";
  const std::string bytes = read_file(trajectory);
  write_file(trajectory, bytes.substr(0, bytes.size() - 5));
  require_one_error(run_cli("collect -q " + cut.string()), trajectory.string() + ": its zstd stream stops short");
  CHECK_FALSE(fs::exists(cut / "runs.csv"));
}

TEST_CASE("a complete run's compressed file that stops short is damage, a failed run's is read as far as it goes and said") {
  TempDir tmp("readers-cut");
  const auto good = recorded_run(tmp.path() / "good", "arc_mas", "--set duration=3600 --set outputs.compression=zstd");
  const std::string bytes = read_file(good / "trajectory.csv.zst");
  REQUIRE(bytes.size() > 1000);
  const auto cut = tmp.path() / "cut";
  fs::copy(good, cut, fs::copy_options::recursive);
  write_file(cut / "trajectory.csv.zst", bytes.substr(0, bytes.size() * 6 / 10));
  const std::string what = (cut / "trajectory.csv.zst").string() + ": its zstd stream stops short";
  // diff read the cut file as a shorter trajectory (exit 1), plot drew it
  // (exit 0), replay ran and then reported a difference (exit 1).
  require_one_error(run_cli(fmt::format("diff {} {}", cut.string(), good.string())), what);
  require_one_error(run_cli(fmt::format("plot {} -o {}", cut.string(), (tmp.path() / "fig").string())), what);
  require_one_error(run_cli(fmt::format("replay {} --out {} -q", cut.string(), (tmp.path() / "again").string())), what);
  CHECK_FALSE(fs::exists(tmp.path() / "again"));

  // A run cut by a full disk: its manifest says failed and the stream that
  // hit the full disk has no end. The readers keep its whole lines, and say
  // that they stop there: diff said "identical" and nothing else.
  const auto disk = tmp.path() / "disk";
  fs::create_directories(disk);
  const bool mounted = ::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=300k") == 0;
  const std::string env =
      mounted ? std::string() : fmt::format("LD_PRELOAD={} ARCMAS_ENOSPC_BYTES={} ", enospc_shim().string(), 300 * 1024);
  const auto full = disk / "run";
  const auto r = run_command(env + cli_path().string() +
                             fmt::format(" run {} {} --out {} -q --set duration=30d --set outputs.compression=zstd",
                                         scenario("case_iib").string(), scenario("arc_mas").string(), full.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  const auto failed = tmp.path() / "failed";
  fs::copy(full, failed, fs::copy_options::recursive);
  if (mounted) ::umount2(disk.c_str(), MNT_DETACH);
  REQUIRE(nlohmann::json::parse(read_file(failed / "manifest.json")).at("status") == "failed");
  const auto d = run_cli(fmt::format("diff {} {}", failed.string(), failed.string()));
  INFO(d.output);
  CHECK(d.exit_code == 0);
  CHECK_THAT(d.output, Catch::Contains("identical"));
  CHECK_THAT(d.output, Catch::Contains("note: " + (failed / "trajectory.csv.zst").string() +
                                       ": its zstd stream stops short, without its end (A is 'failed'): compared up "
                                       "to its last whole line"));
  const auto j = nlohmann::json::parse(run_cli(fmt::format("diff {} {} --json", failed.string(), failed.string())).output);
  CHECK_FALSE(j.at("notes").empty());
}

TEST_CASE("a log line that does not parse is bad input for diff, plot, replay and resume, not the end of the log") {
  TempDir tmp("readers-line");
  const auto good = recorded_run(tmp.path() / "good", "arc_mas", "--set duration=3600");
  for (const std::string file : {"agents/tc_5.jsonl", "orchestrator.jsonl"}) {
    INFO(file);
    const auto bad = tmp.path() / fs::path(file).stem();
    fs::copy(good, bad, fs::copy_options::recursive);
    std::istringstream in(read_file(good / file));
    std::string text, line;
    for (int n = 1; std::getline(in, line); ++n) text += (n == 3 ? std::string("{\"t\": 12, \"u\"") : line) + "\n";
    write_file(bad / file, text);
    const std::string what = (bad / file).string() + ":3: not a JSON line";
    // diff stopped reading the log there and said "identical"; plot drew
    // without the orchestrator's log; replay ran and reported a difference.
    require_one_error(run_cli(fmt::format("diff {} {}", good.string(), bad.string())), what);
    require_one_error(run_cli(fmt::format("plot {} -o {}", bad.string(), (tmp.path() / "fig").string())), what);
    require_one_error(run_cli(fmt::format("replay {} --out {} -q", bad.string(), (tmp.path() / "again").string())),
                      what);
    CHECK_FALSE(fs::exists(tmp.path() / "again"));
    // resume re-executed and was refused at the changed line (exit 1).
    as_killed(bad);
    const auto before = read_tree(bad);
    require_one_error(run_cli("resume -q " + bad.string()), what);
    CHECK(read_tree(bad) == before);
  }
}

TEST_CASE("diff names the first difference of every log, and a log only one run has") {
  TempDir tmp("readers-logs");
  const auto a = recorded_run(tmp.path() / "a", "llm_mas_b", "--set duration=3600");
  struct Case {
    std::string name, what;
    std::function<void(const fs::path&)> edit;
  };
  /** Line @p n (from 1) of @p file, edited as JSON by @p edit. */
  auto edit_line = [](const fs::path& file, int n, const std::function<void(nlohmann::json&)>& edit) {
    std::istringstream in(read_file(file));
    std::string text, line;
    for (int k = 1; std::getline(in, line); ++k) {
      if (k == n) {
        auto j = nlohmann::json::parse(line);
        edit(j);
        line = j.dump();
      }
      text += line + "\n";
    }
    write_file(file, text);
  };
  // Each was "identical: same inputs, trajectories, agent records and metrics", exit 0.
  const std::vector<Case> cases = {
      {"orchestrator", "log orchestrator.jsonl: first differs at line 5 (t = 240 s): A {\"mv.u1\":",
       [&](const fs::path& b) {
         edit_line(b / "orchestrator.jsonl", 5, [](nlohmann::json& j) { j["mv"]["u1"] = 12.5; });
       }},
      {"cassette", "log llm/calls.jsonl: first differs at line 3 (t = 0 s): A {\"response\":",
       [&](const fs::path& b) {
         edit_line(b / "llm" / "calls.jsonl", 3, [](nlohmann::json& j) { j["response"] = "{}"; });
       }},
      {"agent", "agent tc_5: first differs at t = 60 s in record (A {\"detail.attempts\":1}, B {\"detail.attempts\":2})",
       [&](const fs::path& b) {
         edit_line(b / "agents" / "tc_5.jsonl", 2, [](nlohmann::json& j) { j["detail"]["attempts"] = 2; });
       }},
      {"shorter", "log agents/tc_5.jsonl: first differs at line 60 (t = 3540 s): the records agree on their first 59; A has 60, B has 59",
       [&](const fs::path& b) {
         std::string text = read_file(b / "agents" / "tc_5.jsonl");
         text.erase(text.rfind('\n', text.size() - 2) + 1);
         write_file(b / "agents" / "tc_5.jsonl", text);
       }},
      {"agent-gone", "log agents/tc_5.jsonl: only in A", [](const fs::path& b) { fs::remove(b / "agents" / "tc_5.jsonl"); }},
      {"cassette-gone", "log llm/calls.jsonl: only in A", [](const fs::path& b) { fs::remove(b / "llm" / "calls.jsonl"); }},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const auto b = tmp.path() / c.name;
    fs::copy(a, b, fs::copy_options::recursive);
    c.edit(b);
    auto r = run_cli(fmt::format("diff {} {}", a.string(), b.string()));
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains(c.what) && !Catch::Contains("identical"));
    r = run_cli(fmt::format("diff {} {} --json", a.string(), b.string()));
    CHECK(nlohmann::json::parse(r.output).at("identical") == false);
  }
  // The host's wall-clock latency of a call is not part of the run.
  const auto b = tmp.path() / "latency";
  fs::copy(a, b, fs::copy_options::recursive);
  edit_line(b / "llm" / "calls.jsonl", 3, [](nlohmann::json& j) { j["latency_s"] = 99.5; });
  const auto r = run_cli(fmt::format("diff {} {}", a.string(), b.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("identical"));
}
