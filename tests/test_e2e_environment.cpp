// What the user's environment may and may not change. The locale, the time
// zone, the umask, the current folder and relative or absolute paths change
// no output byte (the manifest's wall section apart); a file name that is
// not UTF-8 still gives a run; and the environment variables arcmas reads
// give one line naming them when their value is unusable.
#include <catch2/catch.hpp>

#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.rfind("[warning]", 0) != 0) out.push_back(line);
  return out;
}

/** @p p in single quotes for the shell (the test paths hold no quote). */
std::string q(const fs::path& p) { return fmt::format("'{}'", p.string()); }

/** `arcmas <args>` with @p env (VAR=value words) in its environment. */
CommandResult run_cli_with(const std::string& env, const std::string& args) {
  return run_command(env + " " + cli_path().string() + " " + args);
}

nlohmann::json manifest_without_wall(const fs::path& run) {
  auto m = nlohmann::json::parse(read_file(run / "manifest.json"));
  m.erase("wall");
  // The cassette's size and hash follow its wall-clock latencies (its
  // decoded text, latencies aside, is compared with the other outputs).
  if (m.contains("files"))
    for (const char* cassette : {"llm/calls.jsonl", "llm/calls.jsonl.gz", "llm/calls.jsonl.zst"}) m["files"].erase(cassette);
  return m;
}

void check_same_outputs(const fs::path& a, const fs::path& b) {
  const auto files_a = run_outputs(a), files_b = run_outputs(b);
  CHECK(files_a.size() == files_b.size());
  for (const auto& [name, text] : files_a) {
    INFO("file " << name);
    REQUIRE(files_b.count(name) == 1);
    CHECK(text == files_b.at(name));
  }
  CHECK(manifest_without_wall(a) == manifest_without_wall(b));
}

}  // namespace

TEST_CASE("locale, time zone, umask, current folder and relative paths change no output byte", "[slow]") {
  TempDir tmp("e2e-environment");
  const auto plain = tmp.path() / "plain";
  auto r = run_cli(fmt::format("-q run {} {} --out {} --set duration=3000", q(scenario("case_iib")),
                               q(scenario("llm_mas_c")), q(plain)));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = run_cli(fmt::format("-q compare {} {} {} --seeds 1-2 --jobs 1 --set duration=2000 --out {}",
                          q(scenario("case_iib")), q(scenario("arc")), q(scenario("rule_mas")),
                          q(tmp.path() / "compare-plain")));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  // The same from a folder two levels down, with relative paths, a German
  // and a French locale, a time zone 13 h 45 min ahead of UTC, umask 077 and
  // two jobs. glibc keeps C where the machine lacks a locale, which would
  // make that part of the check empty: the two are compiled into a folder of
  // the test's own (LOCPATH) from Debian's locale sources (package locales).
  const fs::path locales = tmp.path() / "locales";
  fs::create_directories(locales);
  bool have_locales = true;
  for (const char* name : {"de_DE", "fr_FR"}) {
    const auto made = run_command(fmt::format("localedef -i {} -f UTF-8 {}", name, q(locales / (std::string(name) + ".UTF-8"))));
    if (made.exit_code != 0) have_locales = false;
  }
  if (!have_locales) {
    skip_test("localedef cannot build de_DE.UTF-8 and fr_FR.UTF-8 (Debian: locales): the locale part of this check runs in C");
  }
  // A locale that took: the shell's own date in German names a German month.
  if (have_locales)
    CHECK_THAT(run_command(fmt::format("LOCPATH={} LC_ALL=de_DE.UTF-8 date -d 2026-03-01 +%B", q(locales))).output,
               Catch::Contains("März"));
  const fs::path cwd = tmp.path() / "elsewhere" / "deeper";
  fs::create_directories(cwd);
  const auto rel = [&](const fs::path& p) { return q(fs::relative(p, cwd)); };
  const std::string env = fmt::format("umask 077 && LOCPATH={} LC_ALL=de_DE.UTF-8 LANG=fr_FR.UTF-8 TZ=Pacific/Chatham",
                                      q(locales));
  r = run_command(fmt::format("cd {} && {} {} -q run {} {} --out moved --set duration=3000", q(cwd), env,
                              q(cli_path()), rel(scenario("case_iib")), rel(scenario("llm_mas_c"))));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = run_command(fmt::format(
      "cd {} && {} {} -q compare {} {} {} --seeds 1-2 --jobs 2 --set duration=2000 "
      "--out compare-moved",
      q(cwd), env, q(cli_path()), rel(scenario("case_iib")), rel(scenario("arc")),
      rel(scenario("rule_mas"))));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  check_same_outputs(plain, cwd / "moved");
  CHECK((fs::status(cwd / "moved" / "trajectory.csv").permissions() & fs::perms::all) ==
        (fs::perms::owner_read | fs::perms::owner_write));
  for (const char* table : {"table.md", "table.csv"}) {
    INFO(table);
    CHECK(read_file(tmp.path() / "compare-plain" / table) == read_file(cwd / "compare-moved" / table));
  }
  for (const char* run : {"arc-seed1", "arc-seed2", "rule_mas-seed1", "rule_mas-seed2"}) {
    INFO(run);
    check_same_outputs(tmp.path() / "compare-plain" / "runs" / run, cwd / "compare-moved" / "runs" / run);
  }
}

TEST_CASE("an input file whose name is not UTF-8 runs, the manifest names it with U+FFFD") {
  TempDir tmp("e2e-environment-latin1");
  // "é" in Latin-1, as a file system of a Latin-1 locale writes it.
  const fs::path scen = tmp.path() / "case_\xE9.yaml", arch = tmp.path() / "rule_\xE9.yaml";
  fs::copy_file(scenario("case_iib"), scen);
  fs::copy_file(scenario("rule_mas"), arch);
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("-q run {} {} --out {} --set duration=600", q(scen), q(arch), q(out)));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto inputs = nlohmann::json::parse(read_file(out / "manifest.json")).at("inputs");
  REQUIRE(inputs.size() == 2);
  CHECK(inputs[0].at("file") == "case_\xEF\xBF\xBD.yaml");
  CHECK(inputs[1].at("file") == "rule_\xEF\xBF\xBD.yaml");

  r = run_cli(fmt::format("-q compare {} {} --set duration=600 --out {}", q(scen), q(arch),
                          q(tmp.path() / "compare")));
  INFO(r.output);
  CHECK(r.exit_code == 0);

  const fs::path campaign = tmp.path() / "seeds_\xE9.yaml";
  write_file(campaign, fmt::format("name: latin1\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\n"
                                   "set: [duration=600]\n",
                                   scenario("case_iib").string(), scenario("arc").string()));
  r = run_cli(fmt::format("-q sweep {} --out {}", q(campaign), q(tmp.path() / "sweep")));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(read_file(tmp.path() / "sweep" / "campaign.json")).at("file") ==
        "seeds_\xEF\xBF\xBD.yaml");
}

TEST_CASE("an unusable ARCMAS_SCHEMA_DIR is named in one line, exit 2") {
  TempDir tmp("e2e-environment-schema");
  const auto r = run_cli_with("ARCMAS_SCHEMA_DIR=/nonexistent/schemas",
                              fmt::format("run {} {} --out {}", q(scenario("case_iib")), q(scenario("arc")),
                                          q(tmp.path() / "run")));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{"error: ARCMAS_SCHEMA_DIR=/nonexistent/schemas: no run.schema.json there; point "
                                 "it at a schemas/ folder of arcmas, or unset it"});
  CHECK_FALSE(fs::exists(tmp.path() / "run"));
  // Empty is unset.
  CHECK(run_cli_with("ARCMAS_SCHEMA_DIR=", fmt::format("validate {}", q(scenario("case_iib")))).exit_code == 0);
}

TEST_CASE("replay's scratch folder: an empty TMPDIR is /tmp, an unusable one is named") {
  TempDir tmp("e2e-environment-tmpdir");
  const auto run = tmp.path() / "run";
  auto r = run_cli(fmt::format("-q run {} {} --out {} --set duration=600", q(scenario("case_iib")),
                               q(scenario("llm_mas_b")), q(run)));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  r = run_cli_with("TMPDIR=", fmt::format("-q replay {} --out {}", q(run), q(tmp.path() / "replay-1")));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  r = run_cli_with("TMPDIR=/nonexistent/tmp", fmt::format("-q replay {} --out {}", q(run), q(tmp.path() / "replay-2")));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{"error: cannot create a scratch folder for the prompt templates in /nonexistent/tmp "
                                 "(TMPDIR): No such file or directory"});
}

TEST_CASE("plot_run.py with an ARCMAS that cannot be run says so in one line") {
  if (!fs::exists("/usr/bin/python3")) {
    skip_test("no /usr/bin/python3; tools/plot_run.py is not checked");
    return;
  }
  TempDir tmp("e2e-environment-plot-run");
  const auto r = run_command(fmt::format("ARCMAS=/nonexistent/arcmas /usr/bin/python3 {} {} -o {}",
                                         q(source_dir() / "tools" / "plot_run.py"), q(tmp.path() / "run"),
                                         q(tmp.path() / "figs")));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{"tools/plot_run.py is deprecated; running `arcmas plot` instead",
                                 "error: cannot run /nonexistent/arcmas (ARCMAS): No such file or directory"});
}
