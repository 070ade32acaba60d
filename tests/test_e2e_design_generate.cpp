// arcmas design generate: architectures from a design spec, through the real CLI.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "test_support.hpp"

using arcmas::test::read_file;
using arcmas::test::run_cli;
using arcmas::test::scenario;
using arcmas::test::source_dir;
using arcmas::test::TempDir;
using Catch::Matchers::Contains;

namespace {

std::filesystem::path barn_spec() { return source_dir() / "scenarios" / "cowbarn" / "design" / "barn.yaml"; }

std::filesystem::path run_ok(const TempDir& tmp, const std::string& name, const std::filesystem::path& arch) {
  const auto out = tmp.path() / name;
  const auto r = run_cli(fmt::format("run {} {} --out {} -q", scenario("case_iib").string(), arch.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// The numbers after "Kc: " in an architecture's text, in its order.
std::vector<double> gains(const std::string& text) {
  std::vector<double> out;
  static const std::regex kc(R"(\bKc: ([-+0-9.eE]+))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kc); it != std::sregex_iterator(); ++it)
    out.push_back(std::stod((*it)[1].str()));
  return out;
}

// The orchestrator section with its comments taken out: the chain itself.
std::string chain(const std::string& text) {
  std::string s = text.substr(text.find("orchestrator:"));
  s = std::regex_replace(s, std::regex(R"( *#[^\n]*)"), "");
  return s;
}

// A spec on @p scenario_path written into @p dir, the barn's text with @p from replaced by @p to.
std::filesystem::path barn_variant(const TempDir& tmp, const std::string& name,
                                   const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = read_file(barn_spec());
  text = std::regex_replace(text, std::regex("scenario: \\.\\./mixed_4day\\.yaml"),
                            "scenario: " + (source_dir() / "scenarios" / "cowbarn" / "mixed_4day.yaml").string());
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
  }
  const auto p = tmp.path() / name;
  write(p, text);
  return p;
}

}  // namespace

TEST_CASE("design generate: the barn's spec gives Case IIB trajectories byte-identical to arc_mas and rule_mas",
          "[design]") {
  TempDir tmp("e2e-design-generate");
  const auto out = tmp.path() / "arch";
  const auto r = run_cli(fmt::format("design generate {} --out {}", barn_spec().string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("u1: init u0 -> min [tc_5] -> max [cc_1000, tc_20] -> min [tc_0] -> max [cc_3000] -> "
                                "clip [0, 100]"));
  CHECK_THAT(r.output, Contains("u2: direct tc_heater -> clip [0, 100]"));

  // The paper's printed digits, each with where it came from.
  const std::string pi = read_file(out / "validation_swap.yaml");
  CHECK(gains(pi) == std::vector<double>{-14.02, -0.173, -14.02, -14.02, -0.173, 18.08});
  CHECK_THAT(pi, Contains("Kc: -0.173  # SIMC: Kp -9.65661 ppm/%, tau 387.097 s, theta 20 s, rule paper: Kc -0.172593 "
                          "%/ppm; rounded to 3 significant digits"));
  CHECK_THAT(pi, Contains("Ti: 334 s  # SIMC: Ti = min(tau, 4 (tau_c + theta)) = 333.564 s"));
  CHECK(chain(pi) == chain(read_file(scenario("arc_mas"))));

  for (const auto& [generated, shipped] : {std::pair{"validation_swap", "arc_mas"}, {"rule_mas", "rule_mas"}}) {
    INFO(generated << " against " << shipped);
    const auto ours = run_ok(tmp, std::string("gen-") + generated, out / (std::string(generated) + ".yaml"));
    const auto theirs = run_ok(tmp, shipped, scenario(shipped));
    const std::string a = read_file(ours / "trajectory.csv"), b = read_file(theirs / "trajectory.csv");
    CHECK(a.size() > 1000000);  // the whole 74 000 s run, every 2 s
    CHECK(a == b);
  }
  // design check finds nothing wrong in any of the three.
  for (const char* arch : {"validation_swap", "rule_mas", "llm_mas_b"}) {
    const auto c = run_cli(fmt::format("design check {} {}", scenario("case_iib").string(),
                                       (out / (std::string(arch) + ".yaml")).string()));
    INFO(c.output);
    CHECK(c.exit_code == 0);
    CHECK_THAT(c.output, Contains(": 0 errors, 0 warnings"));
  }
  // B runs too (an hour of it: the emulated stand-in answers every poll).
  const auto b = run_cli(fmt::format("run {} {} --out {} -q --set duration=3600", scenario("case_iib").string(),
                                     (out / "llm_mas_b.yaml").string(), (tmp.path() / "b").string()));
  INFO(b.output);
  CHECK(b.exit_code == 0);
  CHECK_THAT(read_file(out / "prompts" / "operator_system.txt"),
             Contains("The actuators: the fan (u1, 0 to 100 %), the heater (u2, 0 to 100 %). More fan lowers T and C. "
                      "More heater raises T."));

  // Its own files it replaces with --force; it never writes over others.
  const auto again = run_cli(fmt::format("design generate {} --out {}", barn_spec().string(), out.string()));
  CHECK(again.exit_code == 2);
  CHECK_THAT(again.output, Contains("exists and is not empty; use --force"));
  CHECK(run_cli(fmt::format("design generate {} --out {} --force", barn_spec().string(), out.string())).exit_code == 0);
  write(out / "notes.txt", "mine\n");
  const auto foreign = run_cli(fmt::format("design generate {} --out {} --force", barn_spec().string(), out.string()));
  CHECK(foreign.exit_code == 2);
  CHECK_THAT(foreign.output, Contains("holds files design generate did not write (notes.txt)"));
  CHECK(read_file(out / "notes.txt") == "mine\n");
}

TEST_CASE("design generate: without rounding, the same chain and pairing with gains within 0.5 % of the paper's",
          "[design]") {
  TempDir tmp("e2e-design-generate-raw");
  const auto spec = barn_variant(tmp, "raw.yaml", {{"round: {Kc: {significant: 3}, Ti: {decimals: 0}}\n", ""}});
  std::string raw = read_file(spec);
  raw = std::regex_replace(raw, std::regex(", round: \\{Kc: \\{significant: 4\\}\\}"), "");
  write(spec, raw);
  REQUIRE(raw.find("round:") == std::string::npos);
  const auto out = tmp.path() / "arch";
  const auto r = run_cli(fmt::format("design generate {} --out {}", spec.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string pi = read_file(out / "validation_swap.yaml");
  CHECK_THAT(pi, Contains("; not rounded"));
  const std::vector<double> paper = {-14.02, -0.173, -14.02, -14.02, -0.173, 18.08};
  const auto ours = gains(pi);
  REQUIRE(ours.size() == paper.size());
  for (std::size_t i = 0; i < paper.size(); ++i) {
    INFO("agent " << i << ": Kc " << ours[i] << ", paper " << paper[i]);
    CHECK(ours[i] != paper[i]);
    CHECK(std::fabs(ours[i] / paper[i] - 1.0) < 0.005);
  }
  CHECK(chain(pi) == chain(read_file(scenario("arc_mas"))));
  std::vector<std::string> names, mvs;
  const std::regex agent(R"(- name: (\w+)\n.*\n    mv: (\w+))");
  for (auto it = std::sregex_iterator(pi.begin(), pi.end(), agent);
       it != std::sregex_iterator(); ++it) {
    names.push_back((*it)[1].str());
    mvs.push_back((*it)[2].str());
  }
  CHECK(names == std::vector<std::string>{"tc_5", "cc_1000", "tc_20", "tc_0", "cc_3000", "tc_heater"});
  CHECK(mvs == std::vector<std::string>{"u1", "u1", "u1", "u1", "u1", "u2"});
}

TEST_CASE("design generate: bad specs are one located line and exit 2, a negative relative gain a warning",
          "[design]") {
  TempDir tmp("e2e-design-generate-bad");
  struct Bad {
    std::string from, to, message;
  };
  const std::vector<Bad> cases = {
      {"cv: C, sp: sp_cc_1000", "cv: CO2, sp: sp_cc_1000",
       ":23:23: constraints[1].cv: unknown CV 'CO2'; the CVs are states of plant 'cowbarn': C, T"},
      {"mv: u2, round", "mv: u3, round", ":27:85: constraints[5].mv: plant 'cowbarn' has no input 'u3'; its inputs: u1, u2"},
      {"{name: u2, label: heater, direct: true}", "{name: u9, label: heater, direct: true}",
       ":20:6: mvs[1].name: plant 'cowbarn' has no input 'u9'"},
      {"n_cows: 80", "n_cows: 0", ":12:1: at: G(0) = [[0, 0.0921956], [0, 0]] (rows T, C, columns u1, u2) is singular"},
      {"n_cows: 80", "cows: 80", ":12:21: at.cows: 'cows' is neither an input nor a disturbance of plant 'cowbarn'"},
      {"direction: upper, priority: comfort, mv: u1, pb: 100", "direction: up, priority: comfort, mv: u1, pb: 100",
       ":23:48: constraints[1].direction: 'up' is not one of lower, upper"},
      {"priority: comfort, mv: u1, pb: 100", "priority: comfort, mv: u2, pb: 100",
       ":27:85: constraints[5].mv: MV 'u2' is direct (split-parallel): one constraint drives it, and 'tc_heater' would be a "
       "second"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    INFO(c.to);
    const auto spec = barn_variant(tmp, fmt::format("bad{}.yaml", i), {{c.from, c.to}});
    const auto out = tmp.path() / fmt::format("out{}", i);
    const auto r = run_cli(fmt::format("design generate {} --out {}", spec.string(), out.string()));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains(spec.string() + c.message));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
    CHECK_FALSE(std::filesystem::exists(out));
  }

  // The quadruple tank at its non-minimum-phase point: the diagonal pairing
  // has a negative relative gain (a warning at its line); left open, the RGA
  // pairs each level with the other tank's valve.
  const std::string quad = fmt::format(
      "design: quad\nscenario: {}\n"
      "mvs:\n  - {{name: v1, label: pump 1, init: v1_0}}\n  - {{name: v2, label: pump 2, init: v2_0}}\n"
      "constraints:\n"
      "  - {{name: level_1, cv: h1, sp: sp_h1, direction: lower, priority: comfort{}}}\n"
      "  - {{name: level_2, cv: h2, sp: sp_h2, direction: lower, priority: comfort{}}}\n",
      scenario("nonminphase", "quadtank").string(), "{}", "{}");
  for (const bool given : {true, false}) {
    INFO((given ? "pairing given" : "pairing left to the RGA"));
    const auto spec = tmp.path() / (given ? "quad_given.yaml" : "quad_rga.yaml");
    std::string text = quad;
    text.replace(text.find("{}"), 2, given ? ", mv: v1" : "");
    text.replace(text.find("{}"), 2, given ? ", mv: v2" : "");
    write(spec, text);
    const auto r = run_cli(fmt::format("design generate {} --out {}", spec.string(), (tmp.path() / spec.stem()).string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    if (given) {
      CHECK_THAT(r.output, Contains(spec.string() + ":7:77: warning: constraints[0]: the pair v1:h1 has a negative "
                                                    "relative gain (-0.635652)"));
      CHECK_THAT(r.output, Contains("warning: constraints[1]: the pair v2:h2 has a negative relative gain"));
    } else {
      CHECK_THAT(r.output, !Contains("warning"));
      CHECK_THAT(r.output, Contains("| level_1 | v2:h1 | 1.63565 |"));
      CHECK_THAT(r.output, Contains("| level_2 | v1:h2 | 1.63565 |"));
    }
  }
}

TEST_CASE("design generate: a plant that gives no model at the spec's point is an error at the spec's line",
          "[design]") {
  // tests/fixtures/tank_plant.cpp with k = 0: a pure integrator (A dh/dt = q),
  // whose A is singular at its initial state and which has no steady state
  // under a held inflow: no G(0), so no pairing and no tuning.
  TempDir tmp("e2e-design-generate-integrator");
  std::ofstream(tmp.path() / "tank.yaml")
      << "scenario: tank\nduration: 20 s\nsample_period: 1 s\nplugin_path: ['"
      << std::filesystem::relative(arcmas::test::test_plugin_dir(), tmp.path()).string()
      << "']\nplant:\n  plugin: tank_plant\n  params: {k: 0}\n  initial: {h: 1}\nactuators:\n  q: {initial: 0.05}\n";
  const std::string body =
      "mvs:\n  - {name: q, label: inflow, init: q0}\n"
      "constraints:\n  - {name: level, cv: h, sp: sp_h, direction: upper, priority: safety, mv: q}\n";
  const auto at_start = tmp.path() / "start.yaml", held = tmp.path() / "held.yaml";
  std::ofstream(at_start) << "design: tank\nscenario: tank.yaml\n" << body;
  std::ofstream(held) << "design: tank\nscenario: tank.yaml\nat: {q: 0.05}\n" << body;
  const auto r = run_cli(fmt::format("design generate {} --out {}", at_start.string(), (tmp.path() / "a").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains(at_start.string() + ":2:1: scenario: A is singular (rank 0 of 1): the plant integrates"));
  const auto h = run_cli(fmt::format("design generate {} --out {}", held.string(), (tmp.path() / "h").string()));
  CHECK(h.exit_code == 2);
  CHECK_THAT(h.output, Contains(held.string() + ":3:1: at: q=0.05: no steady state to linearise at"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "a"));
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "h"));
}

TEST_CASE("design check --spec: the spec's priorities find a swapped safety stage in a chain that declares none",
          "[design]") {
  TempDir tmp("e2e-design-check-spec");
  // Rule-MAS without its priority: keys, tc_0 (safety) and tc_5 (comfort) swapped.
  std::string text = read_file(scenario("rule_mas"));
  text = std::regex_replace(text, std::regex(", priority: [a-z]+\\}"), "}");
  REQUIRE_FALSE(std::regex_search(text, std::regex("priority: (safety|comfort|economics)")));
  text = std::regex_replace(text, std::regex("- min: \\[tc_5\\]"), "- min: [tc_X]");
  text = std::regex_replace(text, std::regex("- min: \\[tc_0\\]"), "- min: [tc_5]");
  text = std::regex_replace(text, std::regex("- min: \\[tc_X\\]"), "- min: [tc_0]");
  const auto arch = tmp.path() / "swapped.yaml";
  write(arch, text);
  const std::string base = fmt::format("design check {} {}", scenario("case_iib").string(), arch.string());

  const auto alone = run_cli(base);
  INFO(alone.output);
  CHECK(alone.exit_code == 0);
  CHECK_THAT(alone.output, Contains("no agent declares a priority"));

  const auto with_spec = run_cli(base + " --spec " + barn_spec().string());
  INFO(with_spec.output);
  CHECK(with_spec.exit_code == 1);
  CHECK_THAT(with_spec.output, Contains(arch.string() + ":37:17: error: priority-order: 'tc_0' (safety, stage 1) "
                                                        "comes before 'cc_1000' (comfort, stage 2)"));

  // An agent's own priority stands; the spec's other word is a warning at the agent.
  write(arch, std::regex_replace(text, std::regex("(name: tc_0, +plugin: rule, mv: u1, period: operator,)"),
                                 "$1 priority: comfort,"));
  const auto disagree = run_cli(base + " --spec " + barn_spec().string());
  INFO(disagree.output);
  CHECK(disagree.exit_code == 0);
  CHECK_THAT(disagree.output, Contains(arch.string() + ":24:5: warning: spec-priority: 'tc_0' declares priority "
                                                       "comfort, the spec"));

  const auto bad = run_cli(base + " --spec " + scenario("rule_mas").string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Contains("rule_mas.yaml:15:1: architecture: unknown key 'architecture'"));
}

namespace {

std::filesystem::path quadtank_spec(const std::string& point) {
  return source_dir() / "scenarios" / "quadtank" / "design" / (point + ".yaml");
}

// Run @p arch on the quadruple tank's scenario @p sc; its metrics.
std::map<std::string, double> quad_run(const TempDir& tmp, const std::string& sc, const std::filesystem::path& arch,
                                       const std::string& name) {
  const auto out = tmp.path() / name;
  const auto r = run_cli(
      fmt::format("run {} {} --out {} -q", scenario(sc, "quadtank").string(), arch.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return arcmas::test::read_metrics(out);
}

}  // namespace

TEST_CASE("design generate: the quadruple tank's loops and overflow guards at both operating points",
          "[design][slow]") {
  using Catch::Matchers::WithinRel;
  TempDir tmp("e2e-design-generate-quadtank");
  struct Point {
    std::string spec;
    std::vector<std::string> scenarios;
    std::string pairs;  // the summary's rows for the loops, by the RGA
  };
  const std::vector<Point> points = {
      {"minphase", {"minphase"}, "| level_1 | v1:h1 | 1.4 |"},
      {"nonminphase", {"nonminphase", "overflow"}, "| level_1 | v2:h1 | 1.63565 |"},
  };
  for (const auto& p : points) {
    INFO(p.spec);
    const auto out = tmp.path() / p.spec;
    const auto g = run_cli(fmt::format("design generate {} --out {}", quadtank_spec(p.spec).string(), out.string()));
    INFO(g.output);
    REQUIRE(g.exit_code == 0);
    CHECK_THAT(g.output, !Contains("warning"));
    CHECK_THAT(g.output, Contains(p.pairs));
    // The guards are paired by the RGA of the upper levels: each pump fills one.
    CHECK_THAT(g.output, Contains("| guard_4 | v1:h4 | 1 |"));
    CHECK_THAT(g.output, Contains("| guard_3 | v2:h3 | 1 |"));
    const std::string loops_first = p.spec == "minphase" ? "v1: direct level_1 -> min [guard_4] -> clip [0, 10]"
                                                         : "v1: direct level_2 -> min [guard_4] -> clip [0, 10]";
    CHECK_THAT(g.output, Contains(loops_first));
    for (const auto& sc : p.scenarios) {
      INFO(sc);
      std::map<std::string, std::map<std::string, double>> m;
      for (const char* arch : {"validation_swap", "rule_mas", "llm_mas_b", "controller"}) {
        const auto c = run_cli(fmt::format("design check {} {}", scenario(sc, "quadtank").string(),
                                           (out / (std::string(arch) + ".yaml")).string()));
        if (std::string(arch) != "controller") {
          INFO(c.output);
          CHECK(c.exit_code == 0);
          CHECK_THAT(c.output, Contains(": 0 errors, 0 warnings"));
        }
        m[arch] = quad_run(tmp, sc, out / (std::string(arch) + ".yaml"), p.spec + "-" + sc + "-" + arch);
      }
      // The controller plugin with the tuned numbers put in is the validation swap's chain.
      const auto swap_dir = tmp.path() / (p.spec + "-" + sc + "-validation_swap");
      const auto ctrl_dir = tmp.path() / (p.spec + "-" + sc + "-controller");
      CHECK(read_file(swap_dir / "trajectory.csv") == read_file(ctrl_dir / "trajectory.csv"));
      if (sc == "overflow") {
        // The override variants keep the upper tank below its 16 cm limit;
        // without overrides (nonminphase_pi.yaml) it reaches the 20 cm rim.
        for (const char* arch : {"validation_swap", "rule_mas", "llm_mas_b"}) {
          INFO(arch);
          CHECK(m[arch].at("h3_max") < 16.0);
          CHECK(m[arch].at("hours_h3_above_limit") == 0.0);
        }
        const auto bare = quad_run(tmp, sc, scenario("nonminphase_pi", "quadtank"), "overflow-no-overrides");
        CHECK(bare.at("h3_max") > 19.9);
      }
    }
    if (p.spec == "nonminphase") {
      // The two-point reading of the crossed pairs gives the delays and the
      // gains that nonminphase_pi.yaml's hand fit found (24.6 s and 36.0 s;
      // Kc 0.268 and 0.316 V/cm), within 2 %.
      const std::string pi = read_file(out / "validation_swap.yaml");
      const auto kc = gains(pi);
      REQUIRE(kc.size() == 4);
      CHECK_THAT(kc[0], WithinRel(0.268, 0.02));
      CHECK_THAT(kc[1], WithinRel(0.316, 0.02));
      CHECK_THAT(pi, Contains("theta 24.6"));
      CHECK_THAT(pi, Contains("theta 35.99"));
      CHECK_THAT(read_file(out / "controller.yaml"),
                 Contains("Kc: 0.265  # level_1's Kc: SIMC: Kp 4.87085 cm/V, tau 83.494 s, theta 24.6065 s (two-point"));
    }
  }
}

TEST_CASE("design generate: loops, controllers and step responses that never settle, badly specified",
          "[design]") {
  TempDir tmp("e2e-design-generate-loops-bad");
  const std::string base = fmt::format(
      "design: quad\nscenario: {}\n"
      "mvs:\n  - {{name: v1, label: pump 1}}\n  - {{name: v2, label: pump 2}}\n"
      "loops:\n  - {{name: level_1, cv: h1, sp: sp_h1}}\n  - {{name: level_2, cv: h2, sp: sp_h2}}\n"
      "constraints:\n  - {{name: guard_4, cv: h4, sp: h_guard, direction: upper, priority: safety}}\n"
      "controller:\n  plugin: quadtank_pi\n  params:\n    v1: {{loop: {{name: level_1, Kc: \"${{level_1.Kc}}\"}}}}\n",
      scenario("minphase", "quadtank").string());
  const auto good = tmp.path() / "good.yaml";
  write(good, base);
  const auto ok = run_cli(fmt::format("design generate {} --out {}", good.string(), (tmp.path() / "good").string()));
  INFO(ok.output);
  REQUIRE(ok.exit_code == 0);
  CHECK_THAT(read_file(tmp.path() / "good" / "controller.yaml"), Contains("Kc: 0.3210602515968901  # level_1's Kc: SIMC: Kp 5.19113 cm/V, tau 62.356 s, theta 0 s, rule paper"));
  struct Bad {
    std::vector<std::pair<std::string, std::string>> edits;
    std::string message;
  };
  const std::vector<Bad> cases = {
      {{{"{name: v1, label: pump 1}", "{name: v1, label: pump 1, init: u0}"},
        {"{name: level_1, cv: h1, sp: sp_h1}", "{name: level_1, cv: h1, sp: sp_h1, mv: v1}"}},
       ":7:40: loops[0].mv: MV 'v1' has its first stage already (init: u0); a loop that holds a setpoint is its MV's "
       "first stage: drop the MV's init"},
      {{{"{name: v1, label: pump 1}", "{name: v1, label: pump 1, init: u0}"}},
       ":7:5: loops[0]: no free MV of the spec has a positive relative gain on h1"},
      {{{"{name: level_1, cv: h1, sp: sp_h1}", "{name: level_1, cv: h1, sp: sp_h1, mv: v1}"},
        {"{name: level_2, cv: h2, sp: sp_h2}", "{name: level_2, cv: h2, sp: sp_h2, mv: v1}"}},
       ":8:40: loops[1].mv: MV 'v1' holds a loop already; 'level_2' would be a second on it"},
      {{{"{name: level_2, cv: h2, sp: sp_h2}", "{name: guard_4, cv: h2, sp: sp_h2}"}},
       ":10:6: constraints[0].name: constraint 'guard_4': the name is taken"},
      {{{"\"${level_1.Kc}\"", "\"${level_9.Kc}\""}},
       ":14:32: controller.params.v1.loop.Kc: no loop or constraint named 'level_9'; the spec's: level_1, level_2, "
       "guard_4"},
      {{{"\"${level_1.Kc}\"", "\"${level_1.Kp}\""}},
       ":14:32: controller.params.v1.loop.Kc: '${level_1.Kp}' is not a reference"},
      {{{"{name: level_1, cv: h1, sp: sp_h1}", "{name: level_1, cv: h1, sp: sp_h1, tau_c: skogestad}"}},
       ":7:40: loops[0].tau_c: v1:h1: the Skogestad rule (tau_c = theta) needs a dead time > 0"},
      {{{"{name: level_1, cv: h1, sp: sp_h1}", "{name: level_1, cv: h9, sp: sp_h1}"}},
       ":7:21: loops[0].cv: unknown CV 'h9'"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    std::string text = base;
    for (const auto& [from, to] : c.edits) {
      INFO(to);
      const auto at = text.find(from);
      REQUIRE(at != std::string::npos);
      text.replace(at, from.size(), to);
    }
    INFO(text);
    const auto spec = tmp.path() / fmt::format("bad{}.yaml", i);
    write(spec, text);
    const auto out = tmp.path() / fmt::format("out{}", i);
    const auto r = run_cli(fmt::format("design generate {} --out {}", spec.string(), out.string()));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains(spec.string() + c.message));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
    CHECK_FALSE(std::filesystem::exists(out));
  }
  // An MV with no first stage at all.
  std::string none = base;
  none.replace(none.find("  - {name: level_2, cv: h2, sp: sp_h2}\n"), 39, "");
  const auto spec = tmp.path() / "no_stage.yaml";
  write(spec, none);
  const auto r = run_cli(fmt::format("design generate {} --out {}", spec.string(), (tmp.path() / "ns").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains(spec.string() + ":5:5: mvs[1]: MV 'v2' has no first stage"));

  // A plant whose step response never settles (an unstable steady state,
  // tests/fixtures/tank_plant.cpp with `unstable`): no model, so no tuning;
  // an error at the spec's scenario line, not a silent number.
  std::ofstream(tmp.path() / "tank.yaml")
      << "scenario: tank\nduration: 20 s\nsample_period: 1 s\nplugin_path: ['"
      << std::filesystem::relative(arcmas::test::test_plugin_dir(), tmp.path()).string()
      << "']\nplant:\n  plugin: tank_plant\n  params: {unstable: true}\nactuators:\n  q: {initial: 0.05}\n";
  const auto unstable = tmp.path() / "unstable.yaml";
  write(unstable, "design: tank\nscenario: tank.yaml\nmvs:\n  - {name: q, label: inflow}\n"
                  "loops:\n  - {name: level, cv: h, sp: sp_h}\n"
                  "constraints: []\n");
  const auto u = run_cli(fmt::format("design generate {} --out {}", unstable.string(), (tmp.path() / "u").string()));
  CHECK(u.exit_code == 2);
  CHECK_THAT(u.output, Contains(unstable.string() + ":2:1: scenario: pair q:h: the step response of h to q does not "
                                                    "settle: the linear model has a pole at 0.1+0i 1/s, not in the left half-plane"));
  CHECK(std::count(u.output.begin(), u.output.end(), '\n') == 1);
  CHECK_FALSE(std::filesystem::exists(tmp.path() / "u"));
}
