// arcmas design analyse through the real CLI: the paper's SIMC table from
// the barn's default plant, the quadruple tank's RGA, zeros and pairing at
// both operating points, what it writes with --out, and its refusals.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

using arcmas::test::run_cli;
using arcmas::test::scenario;
using arcmas::test::TempDir;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {

const std::string kBarnPoint = "--at u1=50 --at u2=0 --at n_cows=80";

std::string barn() { return scenario("mixed_4day").string(); }
std::string tanks(const char* name) { return scenario(name, "quadtank").string(); }

json analyse_json(const std::string& args) {
  const auto r = run_cli("design analyse " + args + " --json");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return json::parse(r.output);
}

const json& pair_of(const json& out, const std::string& mv, const std::string& cv) {
  for (const auto& p : out.at("pairs"))
    if (p.at("mv") == mv && p.at("cv") == cv) return p;
  FAIL("no pair " << mv << ":" << cv);
  return out;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("design analyse gives the paper's SIMC table on the barn at u1 = 50 %, u2 = 0, 80 cows", "[design]") {
  const json out = analyse_json(barn() + " " + kBarnPoint + " --pair u1:C --pair u1:T --pair u2:T");
  // The point it was taken at.
  const auto& point = out.at("operating_point");
  CHECK(point.at("inputs").at("u1").at("value") == 50.0);
  CHECK(point.at("inputs").at("u2").at("value") == 0.0);
  CHECK(point.at("disturbances").at("n_cows").at("value") == 80.0);
  CHECK(point.at("held").size() == 3);
  CHECK(point.at("residual_per_s").get<double>() < 1e-12);
  CHECK(out.at("linearisation").at("jacobian") == "analytic");
  // Kp, tau as the paper's table prints them; Kc, Ti with its rule and the
  // 20 s actuator lag as theta. The table rounds Kp to three digits
  // (-9.657, -0.1189, +0.0922 here), which is all of the difference.
  struct Row {
    const char *mv, *cv;
    double Kp, tau, Kc, Ti;
  };
  for (const Row& r : {Row{"u1", "C", -9.66, 387, -0.173, 387}, Row{"u1", "T", -0.119, 334, -14.02, 334},
                       Row{"u2", "T", 0.092, 334, 18.08, 334}}) {
    INFO(r.mv << " -> " << r.cv);
    const json& p = pair_of(out, r.mv, r.cv);
    CHECK(p.at("Kp").get<double>() == Approx(r.Kp).epsilon(0.005));
    CHECK(p.at("tau_s").get<double>() == Approx(r.tau).epsilon(0.005));
    CHECK(p.at("theta_s").get<double>() == 20.0);
    CHECK(p.at("simc").at("rule") == "paper");
    CHECK(p.at("simc").at("Kc").get<double>() == Approx(r.Kc).epsilon(0.005));
    CHECK(p.at("simc").at("Ti_s").get<double>() == Approx(r.Ti).epsilon(0.005));
  }
  CHECK(pair_of(out, "u1", "C").at("Kp_unit") == "ppm/%");
  CHECK(pair_of(out, "u1", "C").at("simc").at("Kc_unit") == "%/ppm");
  // The barn's C does not see the heater: G(0) is lower triangular, the RGA the identity.
  const auto& G = out.at("gain").at("G0");
  CHECK(G.at(0).at(1).get<double>() == 0.0);
  CHECK(out.at("rga").at("diagonal").at(0).get<double>() == Approx(1.0));
  CHECK(out.at("rga").at("diagonal").at(1).get<double>() == Approx(1.0));
  CHECK(out.at("niederlinski").at("value").is_null());  // u1 serves two CVs
  CHECK(out.at("zeros").at("values").empty());
  CHECK(out.at("poles").size() == 4);  // C, T and the two lags
  CHECK(out.at("warnings").empty());
}

TEST_CASE("design analyse: the text says at every section the point it was taken at", "[design]") {
  const auto r = run_cli("design analyse " + barn() + " " + kBarnPoint + " --pair u1:C");
  REQUIRE(r.exit_code == 0);
  const std::string at = "_At: C = 936.129 ppm, T = 3.37565 degC; u1 = 50 %, u2 = 0 %; T_out = -4 degC, n_cows = 80";
  std::size_t sections = 0, stamped = 0;
  for (std::size_t p = r.output.find("\n## "); p != std::string::npos; p = r.output.find("\n## ", p + 1)) {
    ++sections;
    const std::size_t next = r.output.find("\n## ", p + 1);
    if (r.output.substr(p, next - p).find(at) != std::string::npos) ++stamped;
  }
  CHECK(sections == 6);            // the point itself, the model, G(0), interaction, poles and zeros, pairs
  CHECK(stamped == sections - 1);  // every section but the point's own
  CHECK_THAT(r.output, Contains("| u1 -> C | -9.65661 ppm/% | 387.097 | 20 |"));
}

TEST_CASE("design analyse: finite differences agree with the Jacobian, and --no-lags drops the lag states", "[design]") {
  const json exact = analyse_json(barn() + " " + kBarnPoint + " --pair u1:C");
  const json fd = analyse_json(barn() + " " + kBarnPoint + " --pair u1:C --finite-differences --no-lags");
  CHECK(fd.at("linearisation").at("jacobian") == "finite_differences");
  CHECK(fd.at("linearisation").at("lags_included") == false);
  CHECK(exact.at("linearisation").at("lags_included") == true);
  CHECK(fd.at("state_space").at("states").size() == 2);
  CHECK(exact.at("state_space").at("states").size() == 4);
  CHECK(exact.at("state_space").at("states").at(2).at("name") == "u1_act");
  const double k = exact.at("pairs").at(0).at("Kp").get<double>();
  CHECK(fd.at("pairs").at(0).at("Kp").get<double>() == Approx(k).epsilon(1e-6));
  // theta is the scenario's lag either way (the paper's convention).
  CHECK(fd.at("pairs").at(0).at("theta_s").get<double>() == 20.0);
}

TEST_CASE("design analyse on the quadruple tank: RGA diagonal, right-half-plane zero and pairing at P- and P+",
          "[design]") {
  // As plugins/plant/quadtank/tests/test_quadtank_linear.cpp derives them:
  // lambda11 = g1 g2 / (g1 + g2 - 1), 1.40 at P- (pair h1-v1, h2-v2) and
  // -0.64 at P+ (pair h1-v2, h2-v1, lambda12 = 1.636); a zero near
  // +0.013 1/s at P+ alone.
  const json minp = analyse_json(tanks("minphase") + " --pair v1:h1 --pair v2:h2");
  CHECK(minp.at("rga").at("diagonal").at(0).get<double>() == Approx(0.70 * 0.60 / (0.70 + 0.60 - 1)).epsilon(1e-9));
  CHECK(minp.at("rga").at("diagonal").at(1).get<double>() == Approx(1.40).epsilon(1e-9));
  REQUIRE(minp.at("zeros").at("values").size() == 2);
  for (const auto& z : minp.at("zeros").at("values")) {
    CHECK(z.at("re").get<double>() < 0);
    CHECK(z.at("rhp") == false);
  }
  CHECK(minp.at("niederlinski").at("value").get<double>() == Approx(1 / 1.40));
  CHECK(minp.at("warnings").empty());

  const json nmp = analyse_json(tanks("nonminphase") + " --pair v2:h1 --pair v1:h2");
  const double l11 = 0.43 * 0.34 / (0.43 + 0.34 - 1);
  CHECK(nmp.at("rga").at("diagonal").at(0).get<double>() == Approx(l11).epsilon(1e-9));
  CHECK(nmp.at("rga").at("matrix").at(0).at(1).get<double>() == Approx(1.636).epsilon(1e-3));
  CHECK(pair_of(nmp, "v2", "h1").at("relative_gain").get<double>() == Approx(1 - l11).epsilon(1e-9));
  int rhp = 0;
  for (const auto& z : nmp.at("zeros").at("values"))
    if (z.at("rhp") == true) {
      ++rhp;
      CHECK(std::fabs(z.at("re").get<double>() - 0.013) <= 0.0013);
      CHECK(z.at("im").get<double>() == 0.0);
    }
  CHECK(rhp == 1);
  CHECK(nmp.at("niederlinski").at("value").get<double>() == Approx(1 / (1 - l11)));
  REQUIRE(nmp.at("warnings").size() == 1);
  CHECK_THAT(nmp.at("warnings").at(0).get<std::string>(), Contains("right half-plane"));

  // The other pairing at P+: negative relative gains, a negative Niederlinski index.
  const json wrong = analyse_json(tanks("nonminphase") + " --pair v1:h1 --pair v2:h2");
  CHECK(wrong.at("niederlinski").at("value").get<double>() == Approx(1 / l11));
  std::string warnings = wrong.at("warnings").dump();
  CHECK_THAT(warnings, Contains("the relative gain is -0.636 < 0"));
  CHECK_THAT(warnings, Contains("Niederlinski index of the pairing is -1.57 < 0"));
}

TEST_CASE("design analyse: without --pair every state is a CV, and a non-square G gets no zeros and says why",
          "[design]") {
  const json out = analyse_json(tanks("minphase"));
  CHECK(out.at("gain").at("cvs").size() == 4);
  CHECK(out.at("rga").at("method") == "pseudo-inverse");
  CHECK(out.at("zeros").at("values").empty());
  CHECK_THAT(out.at("zeros").at("note").get<std::string>(), Contains("4 CVs and 2 MVs"));
  // At the scenario's initial state: nothing held, and a steady state all the same.
  CHECK(out.at("operating_point").at("held").empty());
  CHECK(out.at("operating_point").at("states").at("h1").at("value").get<double>() == Approx(12.263).epsilon(1e-4));
}

TEST_CASE("design analyse: bad names and a singular G(0) are one error line and exit 2", "[design]") {
  struct Bad {
    std::string args, message;
  };
  const std::string b = barn();
  for (const Bad& c : {
           Bad{b + " --at u3=5", "error: --at u3=5: unknown name 'u3'; plant 'cowbarn' has the inputs u1, u2"},
           Bad{b + " --at T=5", "error: --at T=5: 'T' is a state of plant 'cowbarn'; a state is solved"},
           Bad{b + " --at u1=120", "error: --at u1=120: outside the range of 'u1', 0 to 100 %"},
           Bad{b + " --at u1=50 --at u1=60", "'u1' is held twice"},
           Bad{b + " --at u1", "error: --at 'u1': expected NAME=NUMBER"},
           Bad{b + " --pair fan:C", "error: --pair fan:C: unknown MV 'fan'; plant 'cowbarn' has the inputs u1, u2"},
           Bad{b + " --pair u1:RH", "error: --pair u1:RH: unknown CV 'RH'; the CVs are states of plant 'cowbarn': C, T"},
           Bad{b + " --pair u2:C", "error: --pair u2:C: G(0) of the pair is zero (0): u2 does not move C"},
           Bad{b + " --cv T --pair u1:C", "CV 'C' is not among the --cv given (T)"},
           // No cows, no heat: C sits at C_out and T at T_out whatever the fan does.
           Bad{b + " --at n_cows=0", "error: G(0) = [[0, 0], [0, 0.0921956]] (rows C, T, columns u1, u2) is singular "
                                     "(rank 1 of 2)"},
           Bad{b + " " + kBarnPoint + " --pair u1:C --tau-c skogestad --at u2=0",
               "'u2' is held twice"},
       }) {
    INFO(c.args);
    const auto r = run_cli("design analyse " + c.args);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains(c.message));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);  // one line, nothing else
  }
  // The singular case names the point it was found at.
  CHECK_THAT(run_cli("design analyse " + b + " --at n_cows=0").output,
             Contains("(at C = 420 ppm, T = -4 degC; u1 = 50 %, u2 = 0 %; T_out = -4 degC, n_cows = 0"));
}

TEST_CASE("design analyse --out writes analysis.json and analysis.md and never over files it did not write",
          "[design]") {
  TempDir tmp("design-analyse-out");
  const auto dir = tmp.path() / "barn";
  const std::string args = "design analyse " + barn() + " " + kBarnPoint + " --pair u1:C --out " + dir.string();
  const auto first = run_cli(args);
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  const json written = json::parse(read(dir / "analysis.json"));
  CHECK(written.at("pairs").at(0).at("Kp").get<double>() == Approx(-9.66).epsilon(0.005));
  CHECK_THAT(read(dir / "analysis.md"), Contains("## Steady-state gain G(0)"));
  CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator{}) == 2);

  const auto again = run_cli(args);
  CHECK(again.exit_code == 2);
  CHECK_THAT(again.output, Contains("exists and is not empty; use --force"));
  CHECK(run_cli(args + " --force").exit_code == 0);

  { std::ofstream(dir / "notes.txt") << "mine\n"; }
  const auto foreign = run_cli(args + " --force");
  CHECK(foreign.exit_code == 2);
  CHECK_THAT(foreign.output, Contains("holds files design analyse did not write (notes.txt)"));
  CHECK(read(dir / "notes.txt") == "mine\n");

  // The same inputs give the same bytes.
  const auto twin = tmp.path() / "twin";
  REQUIRE(run_cli("design analyse " + barn() + " " + kBarnPoint + " --pair u1:C --out " + twin.string()).exit_code == 0);
  CHECK(read(twin / "analysis.json") == read(dir / "analysis.json"));
  CHECK(read(twin / "analysis.md") == read(dir / "analysis.md"));

  // A refused analysis writes nothing.
  const auto bad_dir = tmp.path() / "bad";
  CHECK(run_cli("design analyse " + barn() + " --at n_cows=0 --out " + bad_dir.string()).exit_code == 2);
  CHECK_FALSE(std::filesystem::exists(bad_dir));
}

TEST_CASE("design analyse: a plant whose pumps act alike has a singular G(0), and a given start is no steady state",
          "[design]") {
  TempDir tmp("design-analyse-tiny");
  // With gamma1 + gamma2 = 1 each pump sends the same share of its flow to
  // each side: both columns of G(0) point the same way (det G(0) = 0).
  const auto write = [&](const std::string& gammas) {
    const auto file = tmp.path() / "tanks.yaml";
    std::ofstream(file) << "scenario: tanks\nduration: 10 s\nsample_period: 1 s\n"
                           "plant:\n  plugin: quadtank\n  params: {operating_point: minimum_phase, "
                        << gammas
                        << "}\n  initial: {h1: 10, h2: 10, h3: 2, h4: 2}\n"
                           "actuators:\n  v1: {initial: 3.0}\n  v2: {initial: 3.0}\n";
    return file.string();
  };
  // A bad scenario is the located line a run would give.
  const auto typo = run_cli("design analyse " + write("gama1: 0.5"));
  CHECK(typo.exit_code == 2);
  CHECK_THAT(typo.output, Contains("tanks.yaml:6:"));
  CHECK_THAT(typo.output, Contains("plant.params.gama1: unknown key 'gama1'"));

  const std::string alike = write("gamma1: 0.5, gamma2: 0.5");
  for (const std::string& at : {std::string(""), std::string(" --at v1=3")}) {
    const auto r = run_cli("design analyse " + alike + at + " --pair v1:h1 --pair v2:h2");
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains("(rows h1, h2, columns v1, v2) is singular (rank 1 of 2)"));
  }
  // The same start with the paper's P- valves: an answer, and a warning
  // that it is about a point the plant moves from.
  const json out = analyse_json(write("gamma1: 0.7, gamma2: 0.6") + " --pair v1:h1 --pair v2:h2");
  CHECK(out.at("operating_point").at("residual_per_s").get<double>() > 1e-3);
  REQUIRE(out.at("warnings").size() == 1);
  CHECK_THAT(out.at("warnings").at(0).get<std::string>(), Contains("the point is not a steady state: h1 moves"));
  const json solved = analyse_json(write("gamma1: 0.7, gamma2: 0.6") + " --at v1=3 --pair v1:h1 --pair v2:h2");
  CHECK(solved.at("warnings").empty());
  CHECK(solved.at("rga").at("diagonal").at(0).get<double>() == Approx(1.4).epsilon(1e-9));
}

TEST_CASE("design analyse of a plant with no Jacobian uses finite differences, and an integrator has no G(0)",
          "[design]") {
  // tests/fixtures/tank_plant.cpp: A dh/dt = q - k sqrt(h), no analytic
  // Jacobian. At q: h = (q / k)^2, G(0) = 2 sqrt(h) / k, tau = 2 A sqrt(h) / k;
  // with A = 1, k = 0.1, q = 0.05: h = 0.25 m, G(0) = 10 m per m3/s, tau = 10 s.
  TempDir tmp("design-analyse-tank");
  const auto write = [&](const std::string& params, const std::string& initial) {
    const auto file = tmp.path() / "tank.yaml";
    std::ofstream(file) << "scenario: tank\nduration: 20 s\nsample_period: 1 s\nplugin_path: ['"
                        << std::filesystem::relative(arcmas::test::test_plugin_dir(), tmp.path()).string()
                        << "']\nplant:\n  plugin: tank_plant\n  params: " << params << "\n"
                        << initial << "actuators:\n  q: {initial: 0.05}\n";
    return file.string();
  };
  const json out = analyse_json(write("{k: 0.1}", "") + " --pair q:h --tau-c '5 s'");
  CHECK(out.at("linearisation").at("jacobian") == "finite_differences");
  CHECK(out.at("operating_point").at("states").at("h").at("value").get<double>() == Approx(0.25));
  const json& p = out.at("pairs").at(0);
  CHECK(p.at("Kp").get<double>() == Approx(10.0).epsilon(1e-6));
  CHECK(p.at("Kp_unit") == "m/(m3/s)");
  CHECK(p.at("tau_s").get<double>() == Approx(10.0).epsilon(1e-6));
  CHECK(p.at("theta_s").get<double>() == 0.0);
  CHECK(p.at("simc").at("Kc").get<double>() == Approx(10.0 / (10.0 * 5.0)).epsilon(1e-6));
  const auto text = run_cli("design analyse " + write("{k: 0.1}", ""));
  CHECK_THAT(text.output, Contains("From central finite differences (the plant has no analytic Jacobian)."));

  // k = 0: a pure integrator. Started where the scenario says, A is zero;
  // held at an inflow, there is no steady state to solve for.
  const std::string integrator = write("{k: 0}", "  initial: {h: 1}\n");
  const auto at_start = run_cli("design analyse " + integrator);
  CHECK(at_start.exit_code == 2);
  CHECK_THAT(at_start.output, Contains("error: A is singular (rank 0 of 1): the plant integrates at this point"));
  const auto held = run_cli("design analyse " + integrator + " --at q=0.05");
  CHECK(held.exit_code == 2);
  CHECK_THAT(held.output, Contains("error: --at q=0.05: no steady state to linearise at: plant 'tank_plant' has no "
                                   "steady state to solve for"));
}
