// SIMC settings (design/simc) against the paper's table of the barn's three
// loops, and the rules' refusals.
#include <catch2/catch.hpp>

#include <stdexcept>

#include "design/simc.hpp"

using arcmas::design::Fopdt;
using arcmas::design::simc;
using arcmas::design::TauCRule;

TEST_CASE("SIMC with the paper's rule gives the barn's table from its Kp and tau", "[design]") {
  const TauCRule paper = TauCRule::parse("paper");
  // The table prints Kp to three digits, so Kc agrees to about 0.1 %.
  struct Row {
    double Kp, tau, Kc, Ti;
  };
  for (const Row& r : {Row{-9.66, 387, -0.173, 387}, Row{-0.119, 334, -14.02, 334}, Row{0.092, 334, 18.08, 334}}) {
    INFO("Kp = " << r.Kp);
    // theta is the 20 s actuator lag; the rule puts tau_c + theta at 0.6 tau.
    const auto pi = simc(Fopdt{r.Kp, r.tau, 20.0}, paper);
    CHECK(pi.Kc == Approx(r.Kc).epsilon(0.005));
    CHECK(pi.Ti == Approx(r.Ti));
    CHECK(pi.tau_c == Approx(0.6 * r.tau - 20.0));
  }
}

TEST_CASE("SIMC: Ti is 4 (tau_c + theta) where that is shorter than tau", "[design]") {
  const auto pi = simc(Fopdt{2.0, 1000.0, 10.0}, TauCRule::parse("skogestad"));
  CHECK(pi.tau_c == 10.0);
  CHECK(pi.Kc == Approx(1000.0 / (2.0 * 20.0)));
  CHECK(pi.Ti == Approx(80.0));
  const auto fixed = simc(Fopdt{-0.5, 100.0, 0.0}, TauCRule::parse("2 min"));
  CHECK(fixed.tau_c == 120.0);
  CHECK(fixed.Kc == Approx(100.0 / (-0.5 * 120.0)));
  CHECK(fixed.Ti == Approx(100.0));
}

TEST_CASE("SIMC refuses a model or a rule that leaves no tuning", "[design]") {
  CHECK_THROWS_AS(simc(Fopdt{0.0, 100.0, 1.0}, TauCRule{}), std::invalid_argument);
  CHECK_THROWS_AS(simc(Fopdt{1.0, 0.0, 1.0}, TauCRule{}), std::invalid_argument);
  CHECK_THROWS_AS(simc(Fopdt{1.0, 100.0, -1.0}, TauCRule{}), std::invalid_argument);
  // The paper's rule with theta past 0.6 tau; Skogestad's with no delay.
  CHECK_THROWS_AS(simc(Fopdt{1.0, 100.0, 60.0}, TauCRule::parse("paper")), std::invalid_argument);
  CHECK_THROWS_AS(simc(Fopdt{1.0, 100.0, 0.0}, TauCRule::parse("skogestad")), std::invalid_argument);
  CHECK_THROWS_AS(TauCRule::parse("fast"), std::invalid_argument);
  CHECK_THROWS_AS(TauCRule::parse("-5 s"), std::invalid_argument);
  CHECK_THROWS_AS(TauCRule::parse("5 parsecs"), std::invalid_argument);
  CHECK(TauCRule::parse("90").text() == "90 s");
}
