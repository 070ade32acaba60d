// A relocatable install, used as a new user would: install arcmas into a
// temporary prefix, build the example plant of examples/out_of_tree_plant
// against that prefix only, install it into the prefix's lib/arcmas/plugins,
// move the whole prefix elsewhere, and run the example's scenario from the
// moved prefix's bin/arcmas with the shipped pi, rule and llm operators (the
// llm one on the emulated stand-in, with the example's own prompt files).
//
// The example's inputs run 0-100 %, the range the shipped rule and llm laws
// assume at the time of writing.
#include <catch2/catch.hpp>

#include <cstdlib>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "cmake_driver.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace arcmas::test;
using Catch::Matchers::Contains;

namespace {

struct Installed {
  std::unique_ptr<TempDir> tmp;
  fs::path prefix;  // where it ended up, after the move
};

const Installed& installed() {
  static std::optional<Installed> made;
  if (made) return *made;
  Installed in;
  in.tmp = std::make_unique<TempDir>("installed-prefix");
  const fs::path first = in.tmp->path() / "first";
  const fs::path build = in.tmp->path() / "plant-build";
  // Everything: the engine, the shipped plugins and their schemas, the SDK.
  run_ok(cmake() + " --install " + sh(binary_dir().string()) + " --prefix " + sh(first.string()));
  REQUIRE(fs::exists(first / "bin" / "arcmas"));
  REQUIRE(fs::exists(first / "lib" / "arcmas" / "plugins" / "llm.so"));
  REQUIRE(fs::exists(first / "share" / "arcmas" / "schemas" / "run.schema.json"));
  REQUIRE(fs::exists(first / "lib" / "cmake" / "arcmas" / "arcmasConfig.cmake"));

  run_ok(configure_against(source_dir() / "examples" / "out_of_tree_plant", build, first));
  run_ok(cmake() + " --build " + sh(build.string()));
  run_ok(cmake() + " --install " + sh(build.string()) + " --prefix " + sh(first.string()));
  REQUIRE(fs::exists(first / "lib" / "arcmas" / "plugins" / "mixing_tank.so"));

  // Relocated: nothing may depend on the prefix it was installed into.
  in.prefix = in.tmp->path() / "moved";
  fs::rename(first, in.prefix);
  made = std::move(in);
  return *made;
}

/** The row of @p rows whose time is closest to @p t, as name -> text. */
std::map<std::string, std::string> row_at(const std::vector<std::vector<std::string>>& rows, double t) {
  std::size_t best = 1;
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (std::fabs(std::stod(rows[i][0]) - t) < std::fabs(std::stod(rows[best][0]) - t)) best = i;
  std::map<std::string, std::string> out;
  for (std::size_t c = 0; c < rows[0].size(); ++c) out[rows[0][c]] = rows[best][c];
  return out;
}

}  // namespace

TEST_CASE("an installed, moved prefix lists and describes its plugins, the out-of-tree plant among them",
          "[install][slow]") {
  const Installed& in = installed();
  const std::string arcmas = sh((in.prefix / "bin" / "arcmas").string());
  const fs::path plugins = in.prefix / "lib" / "arcmas" / "plugins";
  const auto list = run_command(arcmas + " plugins");
  INFO(list.output);
  REQUIRE(list.exit_code == 0);
  CHECK_THAT(list.output, Contains("  1  " + plugins.string() + "\n"));
  CHECK_THAT(list.output, Contains((plugins / "mixing_tank.so").string()));
  CHECK_THAT(list.output, Contains((plugins / "pi.so").string()));
  // It is marked as installed, so it searches its own prefix alone: not the
  // build tree it was built in, not the prefix it was configured for.
  REQUIRE(fs::exists(in.prefix / "share" / "arcmas" / "installed"));
  CHECK(list.output.find((binary_dir() / "plugins").string()) == std::string::npos);
  CHECK(list.output.find("  2  ") == std::string::npos);
  // With ARCMAS_PLUGIN_PATH, that folder comes second.
  const auto with_path =
      run_command("ARCMAS_PLUGIN_PATH=" + sh((binary_dir() / "tests" / "fixtures").string()) + " " + arcmas + " plugins");
  CHECK_THAT(with_path.output, Contains("  2  " + (binary_dir() / "tests" / "fixtures").string() + "\n"));
  // The build tree's own binary still finds the build tree's plugins.
  CHECK_THAT(run_cli("plugins").output, Contains((binary_dir() / "plugins").string()));

  const auto d = run_command(arcmas + " describe mixing_tank");
  INFO(d.output);
  REQUIRE(d.exit_code == 0);
  CHECK_THAT(d.output, Contains("## mixing_tank\n\nplant plugin, version 1.0.0.\n"));
  CHECK_THAT(d.output, Contains("| `p_max` | number | W | `2000000` | > 0 | Power of the element at full output; its MV, "
                                "power, runs over 0..p_max/1000 kW. |"));
}

TEST_CASE("the out-of-tree plant runs with the shipped pi, rule and llm agents from the moved prefix",
          "[install][e2e][slow]") {
  const Installed& in = installed();
  const fs::path example = source_dir() / "examples" / "out_of_tree_plant";
  const fs::path out = in.tmp->path() / "run";
  // LD_DEBUG=files has the dynamic loader name every library it opens: the
  // plugins must come from the moved prefix, none from the build tree.
  const auto r = run_command("cd " + sh(example.string()) + " && LD_DEBUG=files " +
                             sh((in.prefix / "bin" / "arcmas").string()) +
                             " run tank_day.yaml tank_mas.yaml -q --out " + sh(out.string()));
  REQUIRE(r.exit_code == 0);
  const fs::path plugins = in.prefix / "lib" / "arcmas" / "plugins";
  for (const char* so : {"mixing_tank", "pi", "rule", "llm", "emulated", "selector_chain"}) {
    INFO(so);
    CHECK_THAT(r.output, Contains("file=" + (plugins / (std::string(so) + ".so")).string()));
  }
  CHECK_THAT(r.output, !Contains("file=" + (binary_dir() / "plugins").string()));
  // The stand-in says what it is.
  CHECK_THAT(r.output, Contains("emulated stand-in"));

  const auto rows = read_csv(out / "trajectory.csv");
  REQUIRE(rows.size() == 8 * 3600 / 2 + 1);
  auto at = [&](double t, const std::string& col) { return std::stod(row_at(rows, t).at(col)); };
  // The PI loop holds the level at its setpoint through every feed change.
  for (double t : {2 * 3600.0 - 2, 4 * 3600.0 - 2, 6 * 3600.0 - 2, 8 * 3600.0}) {
    INFO("t = " << t);
    CHECK(at(t, "h") == Approx(1.2).margin(0.01));
  }
  // The rule agent keeps T at its lower limit (25 degC, band 2 K) with a cool
  // feed, and needs more power for the colder one.
  for (double t : {2 * 3600.0 - 2, 4 * 3600.0 - 2, 8 * 3600.0}) {
    INFO("t = " << t);
    CHECK(at(t, "T") > 24.0);
    CHECK(at(t, "T") < 26.0);
    CHECK(row_at(rows, t).at("power_winner") == "warm");
  }
  // Not only at those instants: from an hour into each cool feed on, T
  // stays inside the band at every sample (a guard cycling between its slew
  // limits would cross it every few minutes).
  const auto t_col = static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), "T") - rows[0].begin());
  REQUIRE(t_col < rows[0].size());
  double lowest = 100, highest = -100;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double t = std::stod(rows[i][0]);
    if (!((t >= 3600 && t < 7200) || (t >= 3 * 3600.0 && t < 4 * 3600.0))) continue;
    lowest = std::min(lowest, std::stod(rows[i][t_col]));
    highest = std::max(highest, std::stod(rows[i][t_col]));
  }
  CHECK(lowest > 24.0);
  CHECK(highest < 26.0);
  // The power is in kW over the plant's 0..2000: 10 % of that range more.
  CHECK(at(4 * 3600.0 - 2, "power_act") > at(2 * 3600.0 - 2, "power_act") + 200);
  const auto power = static_cast<std::size_t>(std::find(rows[0].begin(), rows[0].end(), "power_act") - rows[0].begin());
  REQUIRE(power < rows[0].size());
  double most = 0;
  // strtod, not stod: the lagged power decays into subnormal numbers, which
  // stod refuses as out of range.
  for (std::size_t i = 1; i < rows.size(); ++i) most = std::max(most, std::strtod(rows[i][power].c_str(), nullptr));
  CHECK(most <= 2000.0);
  CHECK(most > 100.0);  // a percentage would never get here
  // With a 35 degC feed the upper limit (30 degC) cannot be held: the LLM
  // agent has taken the power to 0 and T sits at the feed's temperature.
  CHECK(at(6 * 3600.0 - 2, "power_act") < 0.01);
  CHECK(at(6 * 3600.0 - 2, "T") == Approx(35.0).margin(0.05));
  const auto winner = std::find(rows[0].begin(), rows[0].end(), "power_winner") - rows[0].begin();
  REQUIRE(static_cast<std::size_t>(winner) < rows[0].size());
  std::size_t hot_won = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) hot_won += rows[i][winner] == "hot";
  CHECK(hot_won > 0);

  // One LLM call per operator period, all answered by the stand-in, and its
  // answers were read from the example's own prompts.
  const auto metrics = read_metrics(out);
  CHECK(metrics.at("llm_calls") == 8 * 60);
  CHECK(metrics.at("fallthroughs") == 0);
  CHECK(metrics.at("hours_T_above_31") > 1.9);  // the 35 degC window, 2 h
  const std::string hot = read_file(out / "agents" / "hot.jsonl");
  CHECK_THAT(hot, Contains("\"rationale\":\"[emulated] "));
  CHECK_THAT(hot, Contains("\"mode\":\"SATURATED\""));
  const std::string calls = read_file(out / "llm" / "calls.jsonl");
  CHECK_THAT(calls, Contains("You supervise one limit of an open mixing tank"));
  // The MV's unit and range and the plant's formats reach the prompt.
  CHECK_THAT(calls, Contains("Idle request 2000 kW, strongest request 0 kW."));
  CHECK_THAT(calls, Contains("Proportional band: 2.00 degC"));
}
