// End-to-end against a real Slurm: a single-node cluster on 127.0.0.1
// (tools/ci/slurm_single_node.sh: its own munge key and socket, slurmctld
// and slurmd as root), the array job `arcmas sweep --emit-slurm` writes
// submitted with sbatch and waited for, then `arcmas collect`; the result
// equals a local `--jobs 2` sweep of the same campaign byte for byte in
// every run's metrics and in runs.csv. In CI (CI set) Slurm must be there;
// elsewhere its absence skips the test with a warning.
#include <catch2/catch.hpp>

#include <cstdlib>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

// The cluster's directory is under /tmp: munge's socket path must stay
// short (a Unix socket path has at most 107 bytes).
class Cluster {
 public:
  Cluster() {
    const auto mk = run_command("mktemp -d /tmp/arcmas-slurm-XXXXXX");
    dir_ = mk.output.substr(0, mk.output.find('\n'));
    const auto r = run_command(fmt::format("timeout 120 {} start {} 2>&1", script().string(), dir_.string()));
    started_ = r.exit_code == 0;
    log_ = r.output;
  }
  ~Cluster() {
    run_command(fmt::format("{} stop {} 2>&1", script().string(), dir_.string()));
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;
  bool started() const { return started_; }
  const std::string& log() const { return log_; }
  std::string env() const { return "SLURM_CONF=" + (dir_ / "slurm.conf").string(); }

 private:
  static fs::path script() { return source_dir() / "tools" / "ci" / "slurm_single_node.sh"; }
  fs::path dir_;
  bool started_{false};
  std::string log_;
};

bool have(const char* program) {
  return run_command(fmt::format("command -v {} >/dev/null 2>&1", program)).exit_code == 0;
}

}  // namespace

TEST_CASE("slurm: the emitted array job on a real single-node Slurm equals a local sweep, byte for byte") {
  if (!have("slurmctld") || !have("slurmd") || !have("munged") || !have("sbatch")) {
    skip_test(
        "slurm-wlm or munge is not installed here (tools/install-deps.sh --tests installs them); "
        "the real Slurm test is not run");
    return;
  }
  TempDir tmp("e2e-slurm");
  // Four short runs, one per array task.
  const fs::path campaign = tmp.path() / "campaign.yaml";
  write_file(campaign, fmt::format("name: slurm_check\nscenarios: [{}]\narchitectures: [{}, {}]\nseeds: [1, 2]\n"
                                   "set: [duration=1200]\n",
                                   scenario("case_iib").string(), scenario("arc").string(),
                                   scenario("rule_mas").string()));
  const fs::path on_slurm = tmp.path() / "slurm";
  const fs::path local = tmp.path() / "local";

  Cluster cluster;
  INFO(cluster.log());
  REQUIRE(cluster.started());
  auto emit = run_cli(fmt::format("sweep {} --out {} --emit-slurm", campaign.string(), on_slurm.string()));
  INFO(emit.output);
  REQUIRE(emit.exit_code == 0);
  const fs::path script = on_slurm / "slurm" / "sweep.sbatch";
  CHECK_THAT(read_file(script), Catch::Contains("#SBATCH --array=1-4\n"));
  auto sub = run_command(fmt::format("{} timeout 600 sbatch --wait {} 2>&1", cluster.env(), script.string()));
  INFO(sub.output);
  REQUIRE(sub.exit_code == 0);
  for (int k = 1; k <= 4; ++k)
    CHECK_THAT(read_file(on_slurm / "slurm" / fmt::format("task-{}.out", k)),
               Catch::Contains("4 runs planned, 1 in this slice: 0 already complete, 1 run, 0 failed"));
  auto c1 = run_cli(fmt::format("collect {}", on_slurm.string()));
  INFO(c1.output);
  REQUIRE(c1.exit_code == 0);
  CHECK_THAT(c1.output, Catch::Contains("4 runs, 4 complete"));

  auto sweep = run_cli(fmt::format("-q sweep {} --out {} --jobs 2", campaign.string(), local.string()));
  INFO(sweep.output);
  REQUIRE(sweep.exit_code == 0);
  REQUIRE(run_cli(fmt::format("collect {}", local.string())).exit_code == 0);

  CHECK(read_file(on_slurm / "campaign.json") == read_file(local / "campaign.json"));
  CHECK(read_file(on_slurm / "runs.csv") == read_file(local / "runs.csv"));
  CHECK(read_file(on_slurm / "summary.csv") == read_file(local / "summary.csv"));
  const auto plan = nlohmann::json::parse(read_file(local / "campaign.json"));
  REQUIRE(plan.at("runs").size() == 4);
  for (const auto& r : plan.at("runs")) {
    const std::string id = r.at("id");
    CHECK(read_file(on_slurm / "runs" / id / "metrics.json") == read_file(local / "runs" / id / "metrics.json"));
  }

  // The same array into a folder whose name sbatch and the batch shell would
  // read as more than a name if the script wrote it as it is: sbatch must
  // see one --output word with %% for each % (so that %a still names each
  // task's log), the shell one --out word.
  const fs::path hostile = tmp.path() / "o 'q' $(touch pwned) %a %% #h \"d\"";
  auto quoted = [](const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
  };
  auto emit2 = run_cli(fmt::format("sweep {} --out {} --emit-slurm --tasks 2", quoted(campaign.string()),
                                   quoted(hostile.string())));
  INFO(emit2.output);
  REQUIRE(emit2.exit_code == 0);
  auto sub2 = run_command(fmt::format("cd {} && {} timeout 600 sbatch --wait {} 2>&1", quoted(tmp.path().string()),
                                      cluster.env(), quoted((hostile / "slurm" / "sweep.sbatch").string())));
  INFO(sub2.output);
  REQUIRE(sub2.exit_code == 0);
  for (int k = 1; k <= 2; ++k)
    CHECK_THAT(read_file(hostile / "slurm" / fmt::format("task-{}.out", k)),
               Catch::Contains("4 runs planned, 2 in this slice: 0 already complete, 2 run, 0 failed"));
  CHECK_FALSE(fs::exists(tmp.path() / "pwned"));
  auto c2 = run_cli("collect " + quoted(hostile.string()));
  INFO(c2.output);
  CHECK_THAT(c2.output, Catch::Contains("4 runs, 4 complete"));
  CHECK(read_file(hostile / "runs.csv") == read_file(local / "runs.csv"));
}
