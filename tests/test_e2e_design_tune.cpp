// arcmas design tune through the real CLI: step tests on the barn's default
// plant against the paper's SIMC table, and the refusals.
#include <catch2/catch.hpp>

#include <string>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

using arcmas::test::run_cli;
using arcmas::test::scenario;
using Catch::Matchers::Contains;

namespace {

const nlohmann::json& pair_of(const nlohmann::json& out, const std::string& mv, const std::string& cv) {
  for (const auto& p : out.at("pairs"))
    if (p.at("mv") == mv && p.at("cv") == cv) return p;
  FAIL("no pair " << mv << ":" << cv);
  throw;
}

}  // namespace

TEST_CASE("design tune: the barn's step tests give the paper's SIMC table within 1 %", "[design]") {
  // The paper's parameter table is the cowbarn plugin's default plant, as
  // in mixed_4day.yaml, at u1 = 50 %, u2 = 0 and 80 cows.
  const auto r = run_cli("design tune " + scenario("mixed_4day").string() +
                         " --at u1=50 --at u2=0 --at n_cows=80 --pair u1:C --pair u1:T --pair u2:T --json");
  REQUIRE(r.exit_code == 0);
  const auto out = nlohmann::json::parse(r.output);
  CHECK(out.at("tau_c_rule") == "paper");
  struct Row {
    const char *mv, *cv;
    double Kp, tau, Kc, Ti;
  };
  for (const Row& row : {Row{"u1", "C", -9.66, 387, -0.173, 387}, Row{"u1", "T", -0.119, 334, -14.02, 334},
                         Row{"u2", "T", 0.092, 334, 18.08, 334}}) {
    INFO(row.mv << ":" << row.cv);
    const auto& p = pair_of(out, row.mv, row.cv);
    const auto& c = p.at("convention");
    // Symmetric steps of 1 % of the range, without the 20 s lag; theta is the lag.
    CHECK(p.at("delta").get<double>() == 1.0);
    CHECK(c.at("model").at("Kp").get<double>() == Approx(row.Kp).epsilon(0.01));
    CHECK(c.at("model").at("tau_s").get<double>() == Approx(row.tau).epsilon(0.01));
    CHECK(c.at("model").at("theta_s").get<double>() == 20.0);
    CHECK(c.at("simc").at("Kc").get<double>() == Approx(row.Kc).epsilon(0.01));
    CHECK(c.at("simc").at("Ti_s").get<double>() == Approx(row.Ti).epsilon(0.01));
    // Each step is fitted closely by its first-order model.
    if (!c.at("up").is_null()) CHECK(c.at("up").at("residual").get<double>() < 1e-6);
    // With the lag inside the steps the fitted delay takes most of it, and
    // the settings move by under 1 %: what the paper's convention neglects.
    const auto& l = p.at("lagged");
    CHECK(l.at("model").at("theta_s").get<double>() > 15.0);
    CHECK(l.at("model").at("theta_s").get<double>() < 20.0);
    CHECK(std::abs(p.at("lagged_vs_convention").at("Kc").get<double>()) < 0.01);
    CHECK(std::abs(p.at("lagged_vs_convention").at("Ti").get<double>()) < 0.01);
  }
  // The heater sits at 0 %, its bound: it is stepped up only.
  CHECK(pair_of(out, "u2", "T").at("convention").at("down").is_null());
  CHECK(!pair_of(out, "u1", "C").at("convention").at("down").is_null());
}

TEST_CASE("design tune: the text output names the point, the steps and both settings", "[design]") {
  const auto r = run_cli("design tune " + scenario("mixed_4day").string() + " --at u1=50 --at u2=0 --pair u2:T");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Contains("u1 = 50 %, u2 = 0 %"));
  CHECK_THAT(r.output, Contains("+1 % from 0 (one way: a bound)"));
  CHECK_THAT(r.output, Contains("With the actuator lags inside the steps (theta fitted)"));
}

TEST_CASE("design tune: a pair with no trustworthy model is one error line and exit 2", "[design]") {
  const std::string s = scenario("mixed_4day").string();
  struct Bad {
    std::string args, says;
  };
  for (const Bad& b : {Bad{"--pair u2:C", "the MV does not move it"},
                       Bad{"--pair u1:C --max-window 0.05", "does not settle within 180 s"},
                       Bad{"--pair u1:C --delta 200", "either way from 50 leaves the range of 'u1'"},
                       Bad{"--pair u9:C", "'u9' is no input of plant 'cowbarn'"},
                       Bad{"--pair u1:Q", "'Q' is no state of plant 'cowbarn'"},
                       Bad{"--pair u1:C --at C=900", "is a state"},
                       Bad{"--pair u1", "u1"},
                       Bad{"", "--pair"}}) {
    INFO(b.args);
    const auto r = run_cli("design tune " + s + " " + b.args);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains("error: "));
    CHECK_THAT(r.output, Contains(b.says));
  }
}
