// arcmas resume: a run SIGKILLed at any moment is finished by deterministic
// re-execution and equals, byte for byte, the run that was never killed.
// (llm_mas_b against the loopback server: test_e2e_resume_llm.cpp.)
#include <catch2/catch.hpp>

#include <random>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

// mixed_4day cut to two days to keep the test short; arc writes a row every
// 2 s, so a kill still lands among tens of thousands of lines.
const std::string kDuration = "duration=4d";  // the whole scenario: with rk4 a shorter run is over before most kills

std::vector<std::string> run_args(const std::filesystem::path& out) {
  return {"run", scenario("mixed_4day").string(), scenario("arc").string(), "--out", out.string(), "-q",
          "--set", kDuration};
}

}  // namespace

TEST_CASE("arc on mixed_4day, SIGKILLed at 20 moments, resumes to the uninterrupted run byte for byte", "[slow]") {
  TempDir tmp("resume-arc");
  const auto ref = tmp.path() / "ref";
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set {}", scenario("mixed_4day").string(),
                              scenario("arc").string(), ref.string(), kDuration))
              .exit_code == 0);
  const auto whole = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0);
  const auto expected = run_outputs(ref);

  std::mt19937 rng(12);
  // Over the part of the run that is more than start-up and the last flush
  // (timed from the first row, so start-up, a good part of a fast run,
  // is not in it). The whole run's time includes start-up, so a third of
  // it stays inside the rows even when writing them is the fast part.
  std::uniform_int_distribution<long> at(0, whole.count() / 3);
  int resumed = 0;
  for (int i = 0; i < 20; ++i) {
    // Three in the first 100 ms (start-up, the directory appearing, the first rows).
    const std::chrono::microseconds when(i < 3 ? i * 45000 + 5000 : at(rng));
    const auto out = tmp.path() / fmt::format("k{}", i);
    const int pid = spawn_cli(run_args(out));
    // After the first three, timed from the first row written, so a loaded
    // machine does not push them out of the run.
    if (i >= 3)
      for (int k = 0; k < 2500 && !std::filesystem::exists(out / "trajectory.csv"); ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const bool killed = kill_after(pid, when);
    INFO("kill " << i << " after " << when.count() << " us");
    if (!std::filesystem::exists(out / "manifest.json")) {
      // Killed before the directory was renamed into place: nothing to resume.
      CHECK_FALSE(std::filesystem::exists(out));
      WARN("kill " << i << " after " << when.count() << " us: before the run directory existed");
      continue;
    }
    const auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
    if (!killed || m.at("status") != "running") {
      WARN("kill " << i << " after " << when.count() << " us: the run had ended");
      continue;
    }
    const auto r = run_cli("resume " + out.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(nlohmann::json::parse(read_file(out / "manifest.json")).at("status") == "complete");
    CHECK(run_outputs(out) == expected);
    ++resumed;
    std::filesystem::remove_all(out);
  }
  WARN(resumed << " of 20 kills landed in a running run and were resumed");
  CHECK(resumed >= 16);
}

TEST_CASE("resume cuts a torn last line and records the cut, a prefix that differs is refused, unchanged") {
  TempDir tmp("resume-torn");
  const auto ref = tmp.path() / "ref";
  REQUIRE(run_cli(fmt::format("run {} {} --out {} -q --set duration=6h", scenario("case_iib").string(),
                              scenario("rule_mas").string(), ref.string()))
              .exit_code == 0);
  // A killed run made by hand: the first 1000 rows and agent records, the
  // manifest back to "running", a torn line at the end of the trajectory.
  auto make_killed = [&](const std::filesystem::path& out) {
    std::filesystem::copy(ref, out, std::filesystem::copy_options::recursive);
    std::filesystem::remove(out / "metrics.json");
    auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
    m["status"] = "running";
    write_file(out / "manifest.json", m.dump(2));
    for (const auto& e : std::filesystem::recursive_directory_iterator(out)) {
      if (!e.is_regular_file() || e.path().filename() == "manifest.json") continue;
      const std::string text = read_file(e.path());
      std::size_t cut = 0;
      for (int k = 0; k < 1000 && cut != std::string::npos; ++k) cut = text.find('\n', cut + 1);
      if (cut != std::string::npos) write_file(e.path(), text.substr(0, cut + 1));
    }
  };
  const auto torn = tmp.path() / "torn";
  make_killed(torn);
  const std::string traj = read_file(torn / "trajectory.csv");
  write_file(torn / "trajectory.csv", traj + "1999,0.12");
  auto r = run_cli("resume " + torn.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(run_outputs(torn) == run_outputs(ref));
  const auto m = nlohmann::json::parse(read_file(torn / "manifest.json"));
  CHECK(m.at("resumes").at(0).at("torn_bytes_cut").at("trajectory.csv") == 9);

  const auto changed = tmp.path() / "changed";
  make_killed(changed);
  std::string text = read_file(changed / "trajectory.csv");
  const auto row = text.find("\n200,");
  REQUIRE(row != std::string::npos);
  text[text.find(',', row + 5) + 1] = text[text.find(',', row + 5) + 1] == '9' ? '8' : '9';
  write_file(changed / "trajectory.csv", text);
  const auto before = read_tree(changed);
  r = run_cli("resume " + changed.string());
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("resume refused: trajectory.csv:"));
  CHECK_THAT(r.output, Catch::Contains("(t = 200 s)"));
  auto after = read_tree(changed);
  // Nothing but the manifest's note of the refusal changed.
  CHECK_THAT(after.at("manifest.json"), Catch::Contains("refused"));
  after.erase("manifest.json");
  auto kept = before;
  kept.erase("manifest.json");
  CHECK(after == kept);

  r = run_cli("resume " + ref.string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("status: the run is 'complete'"));
}
