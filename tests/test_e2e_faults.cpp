// The fault suite: runs killed at random moments (start-up included), runs
// on a disk that fills up, an output folder that cannot be written, and
// --force pointed at what is not a run directory. After each, whatever is
// left is whole: every line complete, the manifest parseable with the
// right status, no temporary file.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

/** A file system of @p bytes: a tmpfs where it can be mounted (as root, as
 *  in CI), else the LD_PRELOAD shim that makes write(2) fail with ENOSPC. */
class SmallDisk {
 public:
  SmallDisk(const fs::path& at, std::size_t bytes, const char* options = "") : at_(at) {
    fs::create_directories(at_);
    const std::string opts = fmt::format("size={}{}", bytes, options);
    mounted_ = ::mount("tmpfs", at_.c_str(), "tmpfs", 0, opts.c_str()) == 0;
    if (!mounted_) env_ = fmt::format("LD_PRELOAD={} ARCMAS_ENOSPC_BYTES={} ", enospc_shim().string(), bytes);
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(at_.c_str(), MNT_DETACH);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  /** What to put before the command line. */
  const std::string& env() const { return env_; }
  bool mounted() const { return mounted_; }

 private:
  fs::path at_;
  bool mounted_{false};
  std::string env_;
};

std::string run_args(const std::string& architecture, const fs::path& out, const std::string& extra) {
  return fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(), scenario(architecture).string(),
                     out.string(), extra);
}

/** Everything a stopped, killed or failed run leaves must be whole. After
 *  SIGKILL (@p killed) a line file's last line may be torn at a page
 *  boundary (see drop_torn_tail); every line before it must be whole. */
void require_whole(const fs::path& parent, const fs::path& out, const std::vector<std::string>& statuses,
                   bool killed = false) {
  for (const auto& e : fs::directory_iterator(parent)) {
    INFO(e.path().string());
    CHECK(e.path().filename().string().rfind("." + out.filename().string() + ".arcmas-", 0) != 0);
  }
  if (!fs::exists(out)) return;
  INFO("run directory " << out.string());
  REQUIRE(fs::exists(out / "manifest.json"));
  const auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  CHECK(std::find(statuses.begin(), statuses.end(), m.at("status").get<std::string>()) != statuses.end());
  if (m.at("status") == "failed") CHECK(m.contains("error"));
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const auto& p = e.path();
    INFO(p.string());
    CHECK(p.extension() != ".tmp");
    const bool lines = p.extension() != ".json";
    const std::string text = killed && lines ? drop_torn_tail(read_file(p)) : read_file(p);
    if (text.empty()) continue;
    CHECK(text.back() == '\n');
    if (p.extension() == ".jsonl") {
      std::istringstream in(text);
      std::string line;
      while (std::getline(in, line)) CHECK_NOTHROW(nlohmann::json::parse(line));
    } else if (p.extension() == ".csv") {
      const auto rows = parse_csv(text);
      for (const auto& row : rows) REQUIRE(row.size() == rows[0].size());
    } else if (p.extension() == ".json") {
      CHECK_NOTHROW(nlohmann::json::parse(text));
    }
  }
}

pid_t start(const std::string& args) {
  pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string cmd = "exec " + cli_path().string() + " " + args + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

}  // namespace

TEST_CASE("a run killed at any moment, start-up included, leaves a whole run directory or none") {
  TempDir tmp("fault-kill");
  std::mt19937 rng(20240607);
  struct Case {
    const char* architecture;
    int sig;
    int max_ms;
  };
  // Most kills inside the first 100 ms, where the directory is being set up.
  const std::vector<Case> cases = {{"llm_mas_b", SIGKILL, 100}, {"llm_mas_b", SIGTERM, 100}, {"arc", SIGKILL, 100}, {"arc", SIGTERM, 100}, {"llm_mas_b", SIGKILL, 600}, {"arc_mas", SIGKILL, 600}};
  int n = 0;
  for (int round = 0; round < 3; ++round)
    for (const auto& c : cases) {
      const fs::path parent = tmp.path() / fmt::format("k{}", n++);
      fs::create_directories(parent);
      const fs::path out = parent / "run";
      const int ms = std::uniform_int_distribution<int>(0, c.max_ms)(rng);
      INFO(c.architecture << " signal " << c.sig << " after " << ms << " ms");
      const pid_t pid = start(run_args(c.architecture, out, "--set duration=30d"));
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
      ::kill(pid, c.sig);
      int status = 0;
      ::waitpid(pid, &status, 0);
      if (WIFEXITED(status)) CHECK(WEXITSTATUS(status) <= 1);
      // A hidden sibling may outlive a kill; the rerun removes it.
      std::vector<std::string> statuses{"running", "failed", "interrupted"};
      if (WIFEXITED(status) && WEXITSTATUS(status) == 1) statuses = {"failed", "interrupted"};
      if (fs::exists(out)) require_whole(parent / "..", out, statuses, c.sig == SIGKILL);
      // The rerun is never refused because of what the kill left.
      auto rerun = run_cli(run_args(c.architecture, out, "--force --set duration=600"));
      INFO(rerun.output);
      CHECK(rerun.exit_code == 0);
      require_whole(parent, out, {"complete"});
    }
}

TEST_CASE("a full disk fails the run: exit 1, a failed manifest, whole lines, no temporary file") {
  TempDir tmp("fault-full");
  // 8 KB: not even the manifest fits; the others fill up mid-run.
  for (const std::size_t kb : {8, 40, 200, 600})
    for (const char* architecture : {"llm_mas_b", "arc"}) {
      const fs::path disk = tmp.path() / fmt::format("{}-{}", architecture, kb);
      SmallDisk small(disk, kb * 1024);
      const fs::path out = disk / "run";
      auto r = run_command(small.env() + cli_path().string() + " " + run_args(architecture, out, "--set duration=30d"));
      INFO(architecture << " on " << kb << " KB " << (small.mounted() ? "tmpfs" : "shim") << ": " << r.output);
      CHECK(r.exit_code == 1);
      CHECK_THAT(r.output, !Catch::Contains("terminate"));
      CHECK_THAT(r.output, Catch::Contains("error: "));
      require_whole(disk, out, {"failed"});
      if (fs::exists(out)) {
        const auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
        CHECK_THAT(m.value("error", ""), Catch::Contains("write failed"));
        CHECK_FALSE(fs::exists(out / "metrics.json"));
      }
    }
}

TEST_CASE("an output folder that cannot be written is one error line and no run directory") {
  TempDir tmp("fault-readonly");
  const fs::path parent = tmp.path() / "ro";
  fs::create_directories(parent);
  // As root permissions do not stop a write; a read-only mount does.
  const bool mounted = ::mount("tmpfs", parent.c_str(), "tmpfs", MS_RDONLY, "size=64k") == 0;
  if (!mounted) fs::permissions(parent, fs::perms::owner_read | fs::perms::owner_exec);
  auto r = run_cli(run_args("arc", parent / "run", "--set duration=60"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::StartsWith("error: ") && Catch::Contains("run"));
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(parent / "run"));
  if (mounted)
    ::umount2(parent.c_str(), MNT_DETACH);
  else
    fs::permissions(parent, fs::perms::owner_all);
}

TEST_CASE("only an arcmas run directory is replaced by --force") {
  TempDir tmp("fault-force");
  const fs::path notes = tmp.path() / "mine";
  fs::create_directories(notes);
  write_file(notes / "notes.txt", "my notes\n");
  auto r = run_cli(run_args("arc", notes, "--force --set duration=60"));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("not an arcmas run directory"));
  CHECK(read_file(notes / "notes.txt") == "my notes\n");

  // Nor a file, such as the scenario itself.
  const fs::path copy = tmp.path() / "scenario.yaml";
  fs::copy_file(scenario("case_iib"), copy);
  r = run_cli(fmt::format("run {} {} --out {} -q --force --set duration=60", copy.string(),
                          scenario("arc").string(), copy.string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(read_file(copy) == read_file(scenario("case_iib")));
}

TEST_CASE("a run directory that holds an input of the run is never replaced by --force") {
  TempDir tmp("fault-force-input");
  const fs::path out = tmp.path() / "run";
  REQUIRE(run_cli(run_args("arc", out, "--set duration=60")).exit_code == 0);
  fs::copy_file(scenario("case_iib"), out / "case_iib.yaml");
  auto r = run_cli(fmt::format("run {} {} --out {} -q --force --set duration=60", (out / "case_iib.yaml").string(),
                               scenario("arc").string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("an input of this run"));
  CHECK(fs::exists(out / "case_iib.yaml"));
  CHECK(fs::exists(out / "metrics.json"));
}

TEST_CASE("the run directory appears with its manifest already in it") {
  TempDir tmp("fault-startup");
  const fs::path out = tmp.path() / "run";
  const pid_t pid = start(run_args("llm_mas_b", out, "--set duration=1d"));
  // Poll as fast as we can: the first sight of the directory has a manifest.
  bool seen = false;
  for (int i = 0; i < 200000 && !seen; ++i)
    if (fs::exists(out)) {
      seen = true;
      CHECK(fs::exists(out / "manifest.json"));
    }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  CHECK(seen);
}

TEST_CASE("an API key variable holding CR LF is refused at start-up, named, its value never printed") {
  TempDir tmp("fault-header");
  const fs::path out = tmp.path() / "run";
  auto r = run_command(fmt::format(
      "ARCMAS_TEST_BAD_KEY=\"$(printf 'sk-secret\\r\\nX-Injected: 1')\" {} {}", cli_path().string(),
      fmt::format("run {} {} --out {} -q --set llm_backends.operator.plugin=openai_compat "
                  "--set llm_backends.operator.base_url=http://127.0.0.1:9/v1 --set llm_backends.operator.model=m "
                  "--set llm_backends.operator.api_key_env=ARCMAS_TEST_BAD_KEY",
                  scenario("case_iib").string(), scenario("llm_mas_b").string(), out.string())));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("ARCMAS_TEST_BAD_KEY") && Catch::Contains("control character"));
  CHECK_THAT(r.output, !Catch::Contains("sk-secret") && !Catch::Contains("X-Injected"));
  CHECK_FALSE(fs::exists(out));
}
