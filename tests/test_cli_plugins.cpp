// arcmas plugins and arcmas describe through the real CLI.
#include <catch2/catch.hpp>

#include <filesystem>
#include <regex>
#include <string>

#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace arcmas::test;
using Catch::Matchers::Contains;

namespace {

/** The line of @p text that starts with @p start ("" if none). */
std::string line_starting(const std::string& text, const std::string& start) {
  std::size_t at = text.rfind("\n" + start);
  if (text.rfind(start, 0) == 0)
    at = 0;
  else if (at == std::string::npos)
    return {};
  else
    ++at;
  return text.substr(at, text.find('\n', at) - at);
}

/** The row of parameter @p name in a describe table, split into its cells. */
std::vector<std::string> row_of(const std::string& table, const std::string& name) {
  const std::string line = line_starting(table, "| `" + name + "`");
  std::vector<std::string> cells;
  if (line.empty()) return cells;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += '|';
      ++i;
    } else if (line[i] == '|') {
      cells.push_back(cell.substr(cell.find_first_not_of(' ') == std::string::npos ? cell.size() : cell.find_first_not_of(' ')));
      while (!cells.back().empty() && cells.back().back() == ' ') cells.back().pop_back();
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return cells;
}

}  // namespace

TEST_CASE("arcmas plugins lists kind, name, version, file and folder", "[cli][plugins]") {
  const auto r = run_cli("plugins");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const fs::path dir = binary_dir() / "plugins";
  CHECK_THAT(r.output, Contains("  2  " + dir.string() + "\n"));
  const std::regex pi_row("operator +pi +0\\.1\\.0 +2 +" + (dir / "pi.so").string() + "\n");
  CHECK(std::regex_search(r.output, pi_row));
  const std::regex plant_row("plant +cowbarn +0\\.1\\.0 +2 +");
  CHECK(std::regex_search(r.output, plant_row));
  CHECK(std::regex_search(r.output, std::regex("llm +emulated +0\\.1\\.0 +2 +")));
}

TEST_CASE("arcmas plugins: a name found twice is taken from the first folder", "[cli][plugins]") {
  TempDir tmp("plugins-twice");
  const fs::path later = tmp.path() / "later";
  fs::create_directories(later);
  fs::copy_file(binary_dir() / "plugins" / "pi.so", later / "pi.so");
  // The test fixtures folder holds broken plugins too: listed, not fatal.
  const auto r = run_cli("plugins --plugin-path '" + later.string() + "' --plugin-path '" +
                         (binary_dir() / "tests" / "fixtures").string() + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("  4  " + later.string() + "\n"));
  const std::regex shadowed("operator +pi +0\\.1\\.0 +4 +" + (later / "pi.so").string() + " +not used: " +
                            (binary_dir() / "plugins" / "pi.so").string() + " comes first\n");
  CHECK(std::regex_search(r.output, shadowed));
  CHECK(std::regex_search(r.output, std::regex("plant +tank_plant +1\\.0\\.0 +5 +")));
  CHECK(std::regex_search(r.output, std::regex("\\? +bad_abi +5 .*not a usable plugin: .*ABI version mismatch")));
  CHECK(std::regex_search(r.output, std::regex("name_mismatch .*it calls itself 'not_the_file_name'")));
}

TEST_CASE("arcmas describe prints a shipped plugin's parameters as a table", "[cli][describe]") {
  const auto r = run_cli("describe pi");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("## pi\n\noperator plugin, version 0.1.0.\n"));
  CHECK_THAT(r.output, Contains("| parameter | type | unit | default | bounds | description |"));
  CHECK(row_of(r.output, "cv") == std::vector<std::string>{"`cv` (required)", "string", "", "", "", "Name of the measured signal (the CV)."});
  const auto kc = row_of(r.output, "Kc");
  REQUIRE(kc.size() == 6);
  CHECK(kc[0] == "`Kc` (required)");
  CHECK(kc[2] == "MV unit per CV unit");
  const auto ti = row_of(r.output, "Ti");
  REQUIRE(ti.size() == 6);
  CHECK(ti[1] == "duration");
  CHECK(ti[2] == "s");
  const auto pb = row_of(r.output, "pb");
  REQUIRE(pb.size() == 6);
  CHECK(pb[3] == "");
  CHECK(pb[4] == "> 0");
  CHECK_THAT(r.output, Contains("Sign convention: e = sp - y"));

  // Defaults, enums and bounds of another operator.
  const auto rule = run_cli("describe rule");
  REQUIRE(rule.exit_code == 0);
  CHECK(row_of(rule.output, "rate_max") ==
        std::vector<std::string>{"`rate_max`", "number", "% of the MV's range per minute", "`10`", "> 0",
                                 "Slew limit of the request relative to the agent's own previous proposal, in "
                                 "percent of the width of the MV's range (max - min, from the plant) per minute; "
                                 "the first request, having no previous one, is not slewed (an agent idle at t = "
                                 "0 requests u_idle at once, one active at t = 0 its banded value). The paper "
                                 "states no value; 10 is this implementation's choice."});
  const auto constraint = row_of(rule.output, "constraint");
  REQUIRE(constraint.size() == 6);
  CHECK(constraint[4] == "one of: lower, upper");
  // No default in the schema: the code falls back to the plant's unit for the CV.
  CHECK(row_of(rule.output, "unit")[3] == "");
  CHECK_THAT(row_of(rule.output, "unit")[5], Contains("Default: the unit the plant gives the CV"));
}

TEST_CASE("arcmas describe flattens nested keys, lists and maps", "[cli][describe]") {
  const auto r = run_cli("describe selector_chain smart_chain");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto clip = row_of(r.output, "mvs.<key>[].clip");
  REQUIRE(clip.size() == 6);
  CHECK(clip[0] == "`mvs.<key>[].clip`");  // an alternative: never marked required
  CHECK(clip[1] == "number[]");
  CHECK(clip[2] == "MV unit");
  CHECK(clip[4] == "2 items");
  CHECK(row_of(r.output, "mvs.<key>[].rate_limit")[2] == "MV unit/min");
  CHECK(row_of(r.output, "mvs")[4] == ">= 1 keys");
  // smart_chain: three levels, a map inside an object.
  const auto value = row_of(r.output, "trend.gains.<key>.value");
  REQUIRE(value.size() == 6);
  CHECK(value[0] == "`trend.gains.<key>.value` (required)");
  CHECK(value[4] == ">= 0, <= 500");
  CHECK(row_of(r.output, "trend.gains.<key>.deadband_per_min")[3] == "`0`");
  CHECK(row_of(r.output, "guards[].forbid")[4] == "one of: raise, lower");
  CHECK(row_of(r.output, "dwell")[3] == "`0`");
}

TEST_CASE("arcmas describe: an unknown plugin is one line and exit 2", "[cli][describe]") {
  const auto r = run_cli("describe no_such_plugin");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("error: describe: no_such_plugin: unknown plugin 'no_such_plugin' (searched: "));
  CHECK_THAT(r.output, Contains("available: "));
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);

  const auto missing = run_cli("describe ./nowhere/x.so");
  CHECK(missing.exit_code == 2);
  CHECK(missing.output == "error: describe: ./nowhere/x.so: ./nowhere/x.so: plugin file not found\n");

  const auto broken = run_cli("describe '" + (binary_dir() / "tests" / "fixtures" / "bad_abi.so").string() + "'");
  CHECK(broken.exit_code == 2);
  CHECK_THAT(broken.output, Contains("ABI version mismatch: expected 1, found 99"));
}

TEST_CASE("arcmas describe: a plant's signals with category, unit, range and nominal", "[cli][describe]") {
  const auto r = run_cli("describe quadtank");
  REQUIRE(r.exit_code == 0);
  const auto signals = r.output.substr(r.output.find("### Signals"));
  CHECK(row_of(signals, "h3") == std::vector<std::string>{"`h3`", "state", "cm", "0 to 20", ""});
  // The pumps' nominal is the operating point's voltage (P-, the default: 3 V).
  CHECK(row_of(signals, "v1") == std::vector<std::string>{"`v1`", "input", "V", "0 to 10", "3"});
  CHECK(row_of(signals, "q_d2") == std::vector<std::string>{"`q_d2`", "disturbance", "cm3/s", "", "0"});
  // The range follows the parameters: a plant described with its defaults.
  CHECK(row_of(signals, "h1").at(3) == "0 to 20");
  // An operator has no signals of its own.
  CHECK(run_cli("describe pi").output.find("### Signals") == std::string::npos);
}

TEST_CASE("arcmas describe SCENARIO.yaml: its plant as a run builds it, with the scenario's schedules",
          "[cli][describe]") {
  const auto r = run_cli("describe " + scenario("case_iib").string());
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("plant cowbarn"));
  CHECK(row_of(r.output, "u2") == std::vector<std::string>{"`u2`", "input", "%", "0 to 100", "0"});  // the heater off
  CHECK(row_of(r.output, "u1") == std::vector<std::string>{"`u1`", "input", "%", "0 to 100", ""});
  CHECK(row_of(r.output, "n_cows") == std::vector<std::string>{"`n_cows`", "disturbance", "-", "", "80"});
  CHECK(row_of(r.output, "sp_tc_5") == std::vector<std::string>{"`sp_tc_5`", "schedule", "", "", ""});

  // The scenario's params reach the plant: h_max sets the tanks' range.
  const auto dir = binary_dir() / "test-tmp" / "describe_scenario";
  std::filesystem::create_directories(dir);
  std::string text = read_file(scenario("minphase", "quadtank"));
  const std::string key = "operating_point: minimum_phase\n";
  REQUIRE(text.find(key) != std::string::npos);
  text.replace(text.find(key), key.size(), key + "    h_max: 30\n");
  write_file(dir / "tall.yaml", text);
  const auto tall = run_cli("describe " + (dir / "tall.yaml").string());
  INFO(tall.output);
  REQUIRE(tall.exit_code == 0);
  CHECK(row_of(tall.output, "h1") == std::vector<std::string>{"`h1`", "state", "cm", "0 to 30", ""});

  // A bad scenario: one located line, exit 2.
  std::string barn = read_file(scenario("case_iib"));
  const std::string ua = "    UA: 2000 ";
  REQUIRE(barn.find(ua) != std::string::npos);
  barn.replace(barn.find(ua), ua.size(), "    UA: -1   ");
  write_file(dir / "bad.yaml", barn);
  const auto bad = run_cli("describe " + (dir / "bad.yaml").string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Contains("bad.yaml:26:5: plant.params.UA: -1 is less than the minimum 0"));
  CHECK(std::count(bad.output.begin(), bad.output.end(), '\n') == 1);
}
