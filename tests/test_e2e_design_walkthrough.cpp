// The design walk-through (docs/design-walkthrough.md) as a test: build the
// example plant of examples/design_plant against the SDK installed from this
// tree, then run the design commands and a short compare on it through the
// real CLI and check the figures the page shows: G(0) and its RGA, the
// pairing they give, the SIMC settings the architectures carry, a clean
// check, and the compare table's metrics.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cmake_driver.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace arcmas::test;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

struct BuiltPlant {
  std::unique_ptr<TempDir> tmp;
  fs::path plugins;  // the folder holding blend_tank.so
};

/** The SDK installed into a temporary prefix and the example built against
 *  it: once per process (Catch runs a case again for each section). */
const BuiltPlant& built_plant() {
  static std::optional<BuiltPlant> built;
  if (built) return *built;
  BuiltPlant b;
  b.tmp = std::make_unique<TempDir>("design-walkthrough");
  const fs::path prefix = b.tmp->path() / "prefix";
  const fs::path build = b.tmp->path() / "build";
  run_ok(cmake() + " --install " + sh(binary_dir().string()) + " --prefix " + sh(prefix.string()) +
         " --component sdk");
  run_ok(configure_against(source_dir() / "examples" / "design_plant", build, prefix));
  run_ok(cmake() + " --build " + sh(build.string()));
  REQUIRE(fs::exists(build / "blend_tank.so"));
  b.plugins = build;
  built = std::move(b);
  return *built;
}

std::string example(const std::string& file) {
  return sh((source_dir() / "examples" / "design_plant" / file).string());
}

nlohmann::json cli_json(const std::string& args) {
  const auto r = run_cli(args);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(r.output);
}

/** A compare table.csv as architecture -> column -> value. */
std::map<std::string, std::map<std::string, std::string>> table(const fs::path& csv) {
  const auto rows = read_csv(csv);
  REQUIRE(rows.size() >= 2);
  std::map<std::string, std::map<std::string, std::string>> out;
  for (std::size_t i = 1; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[0].size() && j < rows[i].size(); ++j)
      out[rows[i][0]][rows[0][j]] = rows[i][j];
  return out;
}

/** Kc as the architecture files write it: three significant digits. */
std::string three_digits(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

}  // namespace

TEST_CASE("design walk-through: the stranger's plant analysed, checked and compared",
          "[e2e][design]") {
  const BuiltPlant& plant = built_plant();
  ScopedPluginPath env(plant.plugins.string());
  const std::string scenario = example("blend_day.yaml");

  SECTION("analyse: G(0), its RGA, the pairing it gives and the SIMC settings") {
    const auto a = cli_json("design analyse " + scenario + " --pair u_conc:c --pair u_water:h --json");
    CHECK(a["linearisation"]["jacobian"] == "analytic");
    REQUIRE(a["gain"]["cvs"] == nlohmann::json::array({"h", "c"}));
    REQUIRE(a["gain"]["mvs"] == nlohmann::json::array({"u_conc", "u_water"}));
    // By hand at h = 1 m, c = 120 g/L, q_c = 2 L/s, q_w = 8 L/s, c_feed = 600 g/L:
    // h = (q / k_out)^2 gives dh/dq = 200 s/m2; c = q_c c_feed / q gives
    // dc/dq_c = c_feed q_w / q^2 and dc/dq_w = -c_feed q_c / q^2; one % of
    // a valve is qc_max / 100 = 5e-5 or qw_max / 100 = 1.6e-4 m3/s.
    const auto& g = a["gain"]["G0"];
    CHECK_THAT(g[0][0].get<double>(), WithinRel(0.01, 1e-6));
    CHECK_THAT(g[0][1].get<double>(), WithinRel(0.032, 1e-6));
    CHECK_THAT(g[1][0].get<double>(), WithinRel(2.4, 1e-6));
    CHECK_THAT(g[1][1].get<double>(), WithinRel(-1.92, 1e-6));
    // lambda(c <- u_conc) = 1 - c / c_feed = 0.8.
    const auto& rga = a["rga"]["matrix"];
    CHECK_THAT(rga[0][0].get<double>(), WithinAbs(0.2, 1e-9));
    CHECK_THAT(rga[0][1].get<double>(), WithinAbs(0.8, 1e-9));
    CHECK_THAT(rga[1][0].get<double>(), WithinAbs(0.8, 1e-9));
    CHECK_THAT(rga[1][1].get<double>(), WithinAbs(0.2, 1e-9));
    CHECK_THAT(a["niederlinski"]["value"].get<double>(), WithinRel(1.25, 1e-9));
    CHECK(a["zeros"]["values"].empty());

    // The pairing by the RGA: each CV to the MV of its largest relative gain.
    std::map<std::string, std::string> paired;
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t j = rga[i][0].get<double>() > rga[i][1].get<double>() ? 0 : 1;
      paired[a["gain"]["cvs"][i]] = a["gain"]["mvs"][j];
    }
    CHECK(paired == std::map<std::string, std::string>{{"h", "u_water"}, {"c", "u_conc"}});

    // SIMC, paper rule (tau_c + theta = 0.6 tau): Kc = 1 / (0.6 Kp), Ti = tau,
    // and the architectures carry these settings to three digits.
    const std::string pi_arch = read_file(source_dir() / "examples" / "design_plant" / "blend_pi.yaml");
    std::map<std::string, std::pair<double, double>> simc;
    for (const auto& p : a["pairs"])
      simc[p["mv"].get<std::string>() + ":" + p["cv"].get<std::string>()] = {
          p["simc"]["Kc"].get<double>(), p["simc"]["Ti_s"].get<double>()};
    REQUIRE(simc.size() == 2);
    CHECK_THAT(simc["u_conc:c"].first, WithinRel(1.0 / (0.6 * 2.4), 1e-4));
    CHECK_THAT(simc["u_conc:c"].second, WithinRel(200.0, 1e-4));
    CHECK_THAT(simc["u_water:h"].first, WithinRel(1.0 / (0.6 * 0.032), 1e-4));
    CHECK_THAT(simc["u_water:h"].second, WithinRel(400.0, 1e-4));
    const auto count = [&](const std::string& what) {
      std::size_t n = 0;
      for (auto at = pi_arch.find(what); at != std::string::npos; at = pi_arch.find(what, at + 1)) ++n;
      return n;
    };
    CHECK(count("Kc: " + three_digits(simc["u_conc:c"].first) + ", Ti: 200 s") == 2);  // c_lo, c_hi
    CHECK(count("Kc: " + three_digits(simc["u_water:h"].first) + ",  Ti: 400 s") == 1);  // level

    // The analytic Jacobian agrees with central differences.
    const auto fd = cli_json("design analyse " + scenario +
                             " --pair u_conc:c --pair u_water:h --finite-differences --json");
    CHECK(fd["linearisation"]["jacobian"] != "analytic");
    for (std::size_t i = 0; i < 2; ++i)
      for (std::size_t j = 0; j < 2; ++j)
        CHECK_THAT(fd["gain"]["G0"][i][j].get<double>(),
                   WithinRel(g[i][j].get<double>(), 1e-5));
  }

  SECTION("tune: the step tests confirm the model") {
    const auto t = cli_json("design tune " + scenario + " --pair u_conc:c --pair u_water:h --json");
    REQUIRE(t["pairs"].size() == 2);
    // Kp, tau from the lag-free steps, theta the 5 s valve lag; the fit with
    // the lags inside finds that lag as its dead time.
    const std::map<std::string, std::pair<double, double>> expected = {
        {"c", {2.4, 200.0}}, {"h", {0.032, 400.0}}};
    for (const auto& p : t["pairs"]) {
      const auto& [kp, tau] = expected.at(p["cv"].get<std::string>());
      INFO(p["cv"]);
      CHECK_THAT(p["convention"]["model"]["Kp"].get<double>(), WithinRel(kp, 0.002));
      CHECK_THAT(p["convention"]["model"]["tau_s"].get<double>(), WithinRel(tau, 0.002));
      CHECK(p["convention"]["model"]["theta_s"].get<double>() == 5.0);
      CHECK_THAT(p["lagged"]["model"]["theta_s"].get<double>(), WithinAbs(5.0, 0.3));
      CHECK_THAT(p["convention"]["simc"]["Kc"].get<double>(), WithinRel(1.0 / (0.6 * kp), 0.002));
    }
  }

  SECTION("check: the three architectures are clean") {
    for (const char* arch : {"blend_pi.yaml", "blend_rule.yaml", "blend_llm.yaml"}) {
      const auto c = run_cli("design check " + scenario + " " + example(arch));
      INFO(c.output);
      CHECK(c.exit_code == 0);
      CHECK_THAT(c.output, Contains(": 0 errors, 0 warnings"));
    }
    // And a guard with the wrong sign is found at its Kc.
    std::string pi_arch = read_file(source_dir() / "examples" / "design_plant" / "blend_pi.yaml");
    const std::string good = "sp: c_low,    Kc: 0.694";
    const auto at = pi_arch.find(good);
    REQUIRE(at != std::string::npos);
    pi_arch.replace(at, good.size(), "sp: c_low,    Kc: -0.694");
    const fs::path bad = plant.tmp->path() / "blend_pi_bad_sign.yaml";
    write_file(bad, pi_arch);
    const auto c = run_cli("design check " + scenario + " " + sh(bad.string()));
    INFO(c.output);
    CHECK(c.exit_code == 1);
    CHECK_THAT(c.output, Contains("blend_pi_bad_sign.yaml:15:36: error: gain-sign: 'c_lo' has Kc -0.694"));
  }

  SECTION("compare: the band is defended, and without its guards it is not") {
    // The valve left at its manual setting: the disturbances push c out.
    const fs::path manual = plant.tmp->path() / "blend_manual.yaml";
    write_file(manual, R"(architecture: blend_manual
description: The level loop alone; the concentrate valve at its manual setting.
agents:
  - {name: level, plugin: pi, mv: u_water, period: sample, params: {cv: h, sp: sp_level, Kc: 52.1, Ti: 400 s}}
orchestrator:
  plugin: selector_chain
  period: sample
  params:
    mvs:
      u_water: [{direct: level}, {clip: [0, 100]}]
      u_conc: [{init: u_conc_manual}, {clip: [0, 100]}]
)");
    const fs::path out = plant.tmp->path() / "compare";
    const auto r = run_cli("compare " + scenario + " " + example("blend_pi.yaml") + " " +
                           example("blend_rule.yaml") + " " + example("blend_llm.yaml") + " " +
                           sh(manual.string()) +
                           " --seeds 1-2 -j 2 -q --out " + sh(out.string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    auto rows = table(out / "table.csv");
    REQUIRE(rows.count("blend_pi") == 1);
    REQUIRE(rows.count("blend_rule") == 1);
    REQUIRE(rows.count("blend_llm") == 1);
    REQUIRE(rows.count("blend_manual") == 1);
    const auto num = [&](const std::string& arch, const std::string& col) {
      INFO(arch << " " << col);
      REQUIRE(rows[arch].count(col) == 1);
      return std::stod(rows[arch][col]);
    };
    for (const char* arch : {"blend_pi", "blend_rule", "blend_llm", "blend_manual"})
      CHECK(rows[arch]["completed"] == "2");
    // Steady state of the manual valve: c = 0.002 c_feed / 0.01 = 90 g/L at
    // 450 and 150 g/L at 750, two hours each: outside the band most of them.
    CHECK(num("blend_manual", "hours_c_below_114_median") > 1.5);
    CHECK(num("blend_manual", "hours_c_above_126_median") > 1.5);
    // The PI chain: the figures of the walk-through's table.
    CHECK_THAT(num("blend_pi", "c_max_median"), WithinRel(138.8, 0.005));
    CHECK_THAT(num("blend_pi", "c_min_median"), WithinRel(106.7, 0.005));
    CHECK_THAT(num("blend_pi", "hours_c_above_126_median"), WithinRel(0.386, 0.01));
    CHECK_THAT(num("blend_pi", "hours_c_below_114_median"), WithinRel(0.178, 0.01));
    CHECK_THAT(num("blend_pi", "h_iae_median"), WithinRel(322.7, 0.005));
    // Rule-MAS: out of the band a little longer above it, and a looser level.
    CHECK_THAT(num("blend_rule", "hours_c_above_126_median"), WithinRel(0.588, 0.01));
    CHECK(num("blend_rule", "h_iae_median") > 1.5 * num("blend_pi", "h_iae_median"));
    // B on the emulated stand-in, which the table says.
    CHECK(rows["blend_llm"]["stand_in"] == "true");
    CHECK_THAT(num("blend_llm", "hours_c_above_126_median"), WithinRel(0.547, 0.01));
    CHECK_THAT(num("blend_llm", "hours_c_below_114_median"), WithinRel(0.136, 0.01));
    CHECK(fs::exists(out / "report.html"));
  }

  SECTION("generate: the spec gives blend_pi.yaml's run, and a Rule-MAS and B with the level held by its PI") {
    const fs::path gen = plant.tmp->path() / "blend-gen";
    fs::remove_all(gen);
    const auto g = run_cli("design generate " + example("blend_spec.yaml") + " --out " + sh(gen.string()));
    INFO(g.output);
    REQUIRE(g.exit_code == 0);
    CHECK_THAT(g.output, Contains("| level | u_water:h | 1 | 0.032 | 400 | 5 | 52.0833 | 52.1 | 400 s | comfort loop |"));
    CHECK_THAT(g.output, Contains("u_conc: init u_conc_manual -> max [c_lo] -> min [c_hi] -> clip [0, 100]"));
    CHECK_THAT(g.output, Contains("u_water: direct level -> clip [0, 100]"));
    // The loop is a PI agent in Rule-MAS and B; the rule agents carry Lever B.
    const std::string rm = read_file(gen / "rule_mas.yaml");
    CHECK_THAT(rm, Contains("  - name: level\n    plugin: pi\n"));
    CHECK_THAT(rm, Contains("lever_b: true  # the spec's rule.lever_b"));
    CHECK_THAT(read_file(gen / "llm_mas_b.yaml"), !Contains("rate_limit"));
    for (const char* arch : {"validation_swap", "rule_mas", "llm_mas_b"}) {
      const auto c = run_cli("design check " + scenario + " " + sh((gen / (std::string(arch) + ".yaml")).string()));
      INFO(c.output);
      CHECK(c.exit_code == 0);
      CHECK_THAT(c.output, Contains(": 0 errors, 0 warnings"));
    }
    const fs::path ours = plant.tmp->path() / "gen-pi", theirs = plant.tmp->path() / "hand-pi";
    fs::remove_all(ours);
    fs::remove_all(theirs);
    REQUIRE(run_cli("run " + scenario + " " + sh((gen / "validation_swap.yaml").string()) + " -q --out " +
                    sh(ours.string())).exit_code == 0);
    REQUIRE(run_cli("run " + scenario + " " + example("blend_pi.yaml") + " -q --out " + sh(theirs.string()))
                .exit_code == 0);
    CHECK(read_file(ours / "trajectory.csv") == read_file(theirs / "trajectory.csv"));

    const fs::path out = plant.tmp->path() / "compare-gen";
    fs::remove_all(out);
    const auto r = run_cli("compare " + scenario + " " + sh((gen / "validation_swap.yaml").string()) + " " +
                           sh((gen / "rule_mas.yaml").string()) + " " + sh((gen / "llm_mas_b.yaml").string()) +
                           " --seeds 1-2 -j 2 -q --out " + sh(out.string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    auto rows = table(out / "table.csv");
    const auto num = [&](const std::string& arch, const std::string& col) {
      INFO(arch << " " << col);
      REQUIRE(rows[arch].count(col) == 1);
      return std::stod(rows[arch][col]);
    };
    // The walk-through's figures.
    CHECK_THAT(num("blend_rule_mas", "hours_c_above_126_median"), WithinRel(0.49, 0.01));
    CHECK_THAT(num("blend_rule_mas", "h_iae_median"), WithinRel(330.8, 0.005));
    CHECK_THAT(num("blend_llm_mas_b", "hours_c_above_126_median"), WithinRel(0.5156, 0.01));
    CHECK_THAT(num("blend_llm_mas_b", "hours_c_below_114_median"), WithinRel(0.0942, 0.01));
    CHECK(rows["blend_llm_mas_b"]["stand_in"] == "true");
  }
}
