// End-to-end: what `sweep` checks before it skips a complete run. A
// complete run's manifest records the size and SHA-256 of each of its files;
// a rerun finds a file grown by a line, or a small file changed, and runs
// that run again (a same-size change in a large file only with --verify);
// the check of the 144-run example campaign takes under 10 s; and a sweep on
// a full disk leaves no temporary file behind; the GNU parallel line of
// --emit-slurm, its shards started together, ends as one sweep does.
#include <catch2/catch.hpp>

#include <chrono>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

fs::path write_campaign(const fs::path& dir, const std::string& archs, const std::string& set) {
  const fs::path p = dir / "campaign.yaml";
  write_file(p, fmt::format("name: checked\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\nset: [{}]\n",
                            scenario("case_iib").string(), archs, set));
  return p;
}

std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().string());
  return out;
}

}  // namespace

TEST_CASE("a complete run's manifest records every file's size and SHA-256") {
  TempDir tmp("e2e-files-record");
  const fs::path out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=600", scenario("case_iib").string(),
                               scenario("llm_mas_b").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const json files = json::parse(read_file(out / "manifest.json")).at("files");
  std::set<std::string> on_disk;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.is_regular_file() && e.path().filename() != "manifest.json")
      on_disk.insert(fs::relative(e.path(), out).generic_string());
  std::set<std::string> recorded;
  for (const auto& [name, entry] : files.items()) {
    recorded.insert(name);
    CHECK(entry.at("bytes") == fs::file_size(out / name));
    const auto sum = run_command("sha256sum " + (out / name).string());
    CHECK(sum.output.substr(0, 64) == entry.at("sha256").get<std::string>());
  }
  CHECK(recorded == on_disk);
  CHECK(recorded.count("llm/calls.jsonl") == 1);
  CHECK(recorded.count("metrics.json") == 1);

  // Compressed outputs are recorded as they are on disk, their streams ended.
  const fs::path packed = tmp.path() / "packed";
  r = run_cli(fmt::format("run {} {} --out {} -q --set duration=600 --set outputs.compression=zstd",
                          scenario("case_iib").string(), scenario("llm_mas_b").string(), packed.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const json packed_files = json::parse(read_file(packed / "manifest.json")).at("files");
  REQUIRE(packed_files.contains("llm/calls.jsonl.zst"));
  CHECK(packed_files.at("llm/calls.jsonl.zst").at("bytes") == fs::file_size(packed / "llm" / "calls.jsonl.zst"));
  CHECK(run_outputs(packed).at("llm/calls.jsonl") == run_outputs(out).at("llm/calls.jsonl"));
}

TEST_CASE("sweep runs again a complete run whose files are not as its manifest recorded them") {
  TempDir tmp("e2e-sweep-damaged");
  // rule_mas over the whole of Case IIB: a trajectory of several MB.
  const fs::path campaign = write_campaign(tmp.path(), fmt::format("{}, {}", scenario("rule_mas").string(),
                                                                   scenario("llm_mas_b").string()),
                                           "duration=20000");
  const fs::path out = tmp.path() / "out";
  auto r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto ids = plan_run_ids(out);
  REQUIRE(ids.size() == 2);
  const fs::path rule = out / "runs" / ids[0], llm = out / "runs" / ids[1];
  REQUIRE(fs::file_size(rule / "trajectory.csv") > (1u << 20));
  const auto before_rule = run_outputs(rule), before_llm = run_outputs(llm);

  // As a second writer left it: one line too many in the cassette.
  write_file(llm / "llm" / "calls.jsonl", read_file(llm / "llm" / "calls.jsonl") + "{\"agent\":\"tc_5\"}\n");
  // A same-size edit deep in the (large) trajectory.
  std::string traj = read_file(rule / "trajectory.csv");
  const std::size_t at = traj.size() / 2;
  traj[at] = traj[at] == '1' ? '2' : '1';
  write_file(rule / "trajectory.csv", traj);

  r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains(fmt::format("sweep: run {} says complete but llm/calls.jsonl: ", ids[1])) &&
                           Catch::Contains(" recorded; it is run again"));
  CHECK_THAT(r.output, Catch::Contains("2 runs planned, 2 in this slice: 1 already complete, 1 run, 0 failed"));
  CHECK(run_outputs(llm) == before_llm);
  CHECK(run_outputs(rule) != before_rule);  // the cheap check reads the sizes of large files only

  r = run_cli(fmt::format("sweep {} --out {} -j 2 --verify", campaign.string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains(fmt::format(
                           "sweep: run {} says complete but trajectory.csv: its SHA-256 differs from the one "
                           "recorded; it is run again",
                           ids[0])));
  CHECK_THAT(r.output, Catch::Contains("1 already complete, 1 run, 0 failed"));
  CHECK(run_outputs(rule) == before_rule);

  // A small file changed in place is found by the cheap check too.
  write_file(rule / "metrics.json", read_file(rule / "metrics.json") + " ");
  r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains(fmt::format("sweep: run {} says complete but metrics.json: ", ids[0])));
  CHECK(run_outputs(rule) == before_rule);
}

TEST_CASE("sweep checks the 144 complete runs of the example campaign in under 10 s") {
  TempDir tmp("e2e-sweep-check-time");
  const fs::path campaign = source_dir() / "scenarios" / "cowbarn" / "campaigns" / "case_iib_seeds.yaml";
  const fs::path out = tmp.path() / "out";
  // The plan alone, as --emit-slurm writes it.
  auto r = run_cli(fmt::format("sweep {} --out {} --emit-slurm", campaign.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // One full-length run per architecture, hard-linked into each planned run
  // of it: the sizes and hashes are a full campaign's, the disk is not.
  std::map<std::string, fs::path> source;
  for (const char* arch : {"llm_mas_b", "llm_mas_c", "rule_mas"}) {
    const fs::path dir = tmp.path() / arch;
    r = run_cli(fmt::format("run {} {} --out {} -q", scenario("case_iib").string(), scenario(arch).string(),
                            dir.string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    source[scenario(arch).filename().string()] = dir;
  }
  const json plan = json::parse(read_file(out / "campaign.json"));
  REQUIRE(plan.at("runs").size() == 144);
  std::uintmax_t bytes = 0;
  for (const auto& run : plan.at("runs")) {
    const fs::path from = source.at(fs::path(run.at("architecture").get<std::string>()).filename().string());
    const fs::path to = out / "runs" / run.at("id").get<std::string>();
    for (const auto& e : fs::recursive_directory_iterator(from)) {
      const fs::path target = to / fs::relative(e.path(), from);
      if (e.is_directory()) {
        fs::create_directories(target);
      } else {
        fs::create_directories(target.parent_path());
        fs::create_hard_link(e.path(), target);
        bytes += e.file_size();
      }
    }
  }
  const auto start = std::chrono::steady_clock::now();
  r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("144 runs planned, 144 in this slice: 144 already complete, 0 run, 0 failed"));
  WARN(fmt::format("checked 144 runs ({:.1f} GB) in {:.2f} s", static_cast<double>(bytes) / 1e9, elapsed));
  CHECK(elapsed < 10.0);
}

TEST_CASE("a sweep on a full disk leaves no temporary file behind") {
  TempDir tmp("e2e-sweep-full-disk");
  const fs::path campaign = write_campaign(tmp.path(), scenario("rule_mas").string(), "duration=600");
  const fs::path out = tmp.path() / "out";
  auto r = run_cli(fmt::format("sweep {} --out {} --emit-slurm", campaign.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The disk is full from the start: the worker fails, and so does the
  // sweep's record of how it ended (runs/<id>.result.json).
  r = run_command(fmt::format("LD_PRELOAD={} ARCMAS_ENOSPC_BYTES=1 {} -q sweep {} --out {} -j 1",
                              enospc_shim().string(), cli_path().string(), campaign.string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains(".result.json: cannot write"));
  CHECK(temporaries(out) == std::vector<std::string>{});
}

TEST_CASE("the GNU parallel line runs its shards at once into one directory, as one sweep does") {
  if (run_command("command -v parallel").exit_code != 0) skip_test("no GNU parallel (Debian: parallel)");
  TempDir tmp("e2e-sweep-parallel");
  const fs::path campaign = tmp.path() / "campaign.yaml";
  write_file(campaign, fmt::format("name: shards\nscenarios: [{}]\narchitectures: [{}, {}]\nseeds: [1, 2, 3]\n"
                                   "set: [duration=600]\n",
                                   scenario("case_iib").string(), scenario("arc").string(),
                                   scenario("rule_mas").string()));
  const fs::path local = tmp.path() / "local";
  auto r = run_cli(fmt::format("-q sweep {} --out {} -j 2", campaign.string(), local.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  REQUIRE(run_cli("-q collect " + local.string()).exit_code == 0);

  // The script --emit-slurm writes, its six shards four at a time.
  const fs::path emitted = tmp.path() / "emitted";
  r = run_cli(fmt::format("sweep {} --out {} --emit-slurm --tasks 6", campaign.string(), emitted.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::string script = read_file(emitted / "slurm" / "parallel.sh");
  const std::string nproc = "\"$(nproc)\"";
  REQUIRE(script.find(nproc) != std::string::npos);
  script.replace(script.find(nproc), nproc.size(), "4");
  write_file(emitted / "slurm" / "parallel4.sh", script);
  r = run_command("sh " + (emitted / "slurm" / "parallel4.sh").string());
  INFO(r.output);
  CHECK(r.exit_code == 0);
  REQUIRE(run_cli("-q collect " + emitted.string()).exit_code == 0);
  CHECK(read_file(emitted / "runs.csv") == read_file(local / "runs.csv"));

  // The documented line on an empty directory: the shards start together and
  // one of them writes campaign.json while the others wait to check it.
  const fs::path fresh = tmp.path() / "fresh";
  r = run_command(fmt::format("seq 1 6 | parallel --jobs 6 {} -q sweep {} --out {} --jobs 1 --shard {{}}/6",
                              cli_path().string(), campaign.string(), fresh.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  REQUIRE(run_cli("-q collect " + fresh.string()).exit_code == 0);
  CHECK(read_file(fresh / "runs.csv") == read_file(local / "runs.csv"));
  CHECK(read_file(fresh / "campaign.json") == read_file(local / "campaign.json"));
  CHECK_FALSE(fs::exists(fresh / ".campaign.lock"));
}
