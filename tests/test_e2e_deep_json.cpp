// JSON nested far deeper than anything the project writes, in every file a
// command reads back: a manifest, a cassette line, campaign.json, an agent
// log. Each is refused with one line and exit 2 (the bound is 512 levels,
// arcmas/toolkit/bounded_json.hpp), never a stack overflow in the recursion
// over a parsed tree, nor a rewrite of the whole tree.
// (A deep LLM answer over HTTP: test_e2e_llm.cpp.)
#include <catch2/catch.hpp>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

std::string nested(std::size_t n) { return std::string(n, '[') + std::string(n, ']'); }

/** @p text, an object's JSON text, with a member "junk" holding @p n nested arrays. */
std::string with_deep_member(std::string text, std::size_t n) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  REQUIRE(!text.empty());
  REQUIRE(text.back() == '}');
  text.pop_back();
  return text + ",\"junk\":" + nested(n) + "}\n";
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.rfind("[warning] emulated: ", 0) != 0) out.push_back(line);
  return out;
}

/** Exit 2 and a single line, starting with @p start and saying the text is too deep. */
void require_refused(const CommandResult& r, const std::string& start) {
  INFO(r.output.substr(0, 2000));
  CHECK(r.exit_code == 2);
  const auto lines = lines_of(r.output);
  REQUIRE(lines.size() == 1);
  CHECK_THAT(lines[0], Catch::StartsWith(start));
  CHECK_THAT(lines[0], Catch::Contains("nested deeper than 512 levels"));
}

fs::path run_ok(const fs::path& out, const std::string& arch, const std::string& extra = "") {
  const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=120 {}", scenario("case_iib").string(),
                                     scenario(arch).string(), out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

}  // namespace

TEST_CASE("a manifest with a member 100 000 levels deep: resume, replay, diff and plot refuse it in one line") {
  TempDir tmp("deep-manifest");
  const auto run = run_ok(tmp.path() / "run", "arc");
  const auto file = run / "manifest.json";
  auto m = nlohmann::json::parse(read_file(file));
  m["status"] = "running";  // a killed run, as resume expects
  write_file(file, with_deep_member(m.dump(2), 100'000));
  const std::string before = read_file(file);
  // resume ended with SIGSEGV, replay and diff read past the member.
  const std::string where = file.string() + ":";
  require_refused(run_cli("resume " + run.string()), "error: " + where);
  CHECK(read_file(file) == before);
  require_refused(run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "again").string())),
                  "error: " + where);
  CHECK_FALSE(fs::exists(tmp.path() / "again"));
  const auto other = run_ok(tmp.path() / "other", "arc");
  require_refused(run_cli(fmt::format("diff {} {}", other.string(), run.string())), "error: " + where);
  // The line of the manifest where the member begins to go too deep.
  const auto line = 1 + std::count(before.begin(), before.begin() + before.find("\"junk\""), '\n');
  CHECK_THAT(run_cli("resume " + run.string()).output, Catch::Contains(fmt::format("manifest.json:{}:", line)));
  if (fs::exists("/usr/bin/python3") || run_command("python3 -c 1").exit_code == 0) {
    // plot reads the manifest before it needs matplotlib.
    require_refused(run_cli(fmt::format("plot {} -o {}", run.string(), (tmp.path() / "figs").string())),
                    "error: " + where);
    CHECK_FALSE(fs::exists(tmp.path() / "figs" / "figures.json"));
  }
}

TEST_CASE("a killed run's manifest 10 000 levels deep is refused by resume, not rewritten at 200 MB") {
  TempDir tmp("deep-manifest-10k");
  const auto run = run_ok(tmp.path() / "run", "arc");
  auto m = nlohmann::json::parse(read_file(run / "manifest.json"));
  m["status"] = "running";
  write_file(run / "manifest.json", with_deep_member(m.dump(2), 10'000));
  const std::string before = read_file(run / "manifest.json");
  require_refused(run_cli("resume " + run.string()), "error: " + (run / "manifest.json").string() + ":");
  CHECK(read_file(run / "manifest.json") == before);  // it became a 200 MB file
}

TEST_CASE("a cassette line 100 000 levels deep is refused with its line by replay and by the replay backend") {
  TempDir tmp("deep-cassette");
  const auto run = run_ok(tmp.path() / "run", "llm_mas_b");
  const auto cassette = run / "llm" / "calls.jsonl";
  std::istringstream in(read_file(cassette));
  std::string text, line;
  for (int n = 1; std::getline(in, line); ++n) text += (n == 3 ? with_deep_member(line, 100'000) : line + "\n");
  write_file(cassette, text);
  require_refused(run_cli(fmt::format("replay {} --out {}", run.string(), (tmp.path() / "again").string())),
                  "error: " + cassette.string() + ":3: ");
  CHECK_FALSE(fs::exists(tmp.path() / "again"));
  const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=120 "
                                     "--set 'llm_backends.operator={{plugin: replay, cassette: {}}}'",
                                     scenario("case_iib").string(), scenario("llm_mas_b").string(),
                                     (tmp.path() / "replayed").string(), cassette.string()));
  require_refused(r, "error: --set ");
  CHECK_THAT(r.output, Catch::Contains("cassette: " + cassette.string() + ":3: nested deeper than 512 levels"));
  CHECK_FALSE(fs::exists(tmp.path() / "replayed"));
}

TEST_CASE("an agent record 100 000 levels deep: plot refuses it with its line") {
  if (!fs::exists("/usr/bin/python3") && run_command("python3 -c 1").exit_code != 0)
    skip_test("no Python 3 interpreter for arcmas plot");
  TempDir tmp("deep-agent-log");
  const auto run = run_ok(tmp.path() / "run", "rule_mas");
  const auto log = run / "agents" / "tc_5.jsonl";
  REQUIRE(fs::exists(log));
  std::istringstream in(read_file(log));
  std::string text, line;
  for (int n = 1; std::getline(in, line); ++n) text += (n == 2 ? with_deep_member(line, 100'000) : line + "\n");
  write_file(log, text);
  // A Python traceback (RecursionError) and exit 1 before.
  require_refused(run_cli(fmt::format("plot {} -o {}", run.string(), (tmp.path() / "figs").string())),
                  "error: " + log.string() + ":2:");
}

TEST_CASE("a campaign.json 100 000 levels deep is refused by collect and by a second sweep") {
  TempDir tmp("deep-campaign");
  write_file(tmp.path() / "campaign.yaml",
             fmt::format("name: small\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\nset: [duration=60]\n",
                         scenario("case_iib").string(), scenario("arc").string()));
  const auto out = tmp.path() / "sweep";
  const std::string sweep = fmt::format("sweep {} --out {} -q -j 1", (tmp.path() / "campaign.yaml").string(), out.string());
  REQUIRE(run_cli(sweep).exit_code == 0);
  write_file(out / "campaign.json", with_deep_member(read_file(out / "campaign.json"), 100'000));
  // Both read the plan back and went on as if it were whole.
  for (const auto& args : {"collect " + out.string(), sweep}) {
    INFO(args);
    const auto r = run_cli(args);
    CHECK(r.exit_code == 2);
    const auto lines = lines_of(r.output);
    REQUIRE(lines.size() == 1);
    CHECK_THAT(lines[0], Catch::StartsWith("error: " + (out / "campaign.json").string() + ":"));
  }
}
