// arcmas design: the recipe's commands through the real CLI.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

using arcmas::test::run_cli;
using Catch::Matchers::Contains;

TEST_CASE("design simc prints the paper's CO2-fan settings, in text and JSON", "[design]") {
  const auto text = run_cli("design simc --Kp -9.66 --tau 387 --theta 20");
  REQUIRE(text.exit_code == 0);
  CHECK_THAT(text.output, Contains("Kc -0.172533"));
  CHECK_THAT(text.output, Contains("Ti 387 s"));
  const auto json = run_cli("design simc --Kp 0.092 --tau 334 --theta 20 --tau-c skogestad --json");
  REQUIRE(json.exit_code == 0);
  const auto out = nlohmann::json::parse(json.output);
  CHECK(out.at("rule") == "skogestad");
  CHECK(out.at("tau_c_s").get<double>() == 20.0);
  CHECK(out.at("Kc").get<double>() == Approx(334.0 / (0.092 * 40.0)));
  CHECK(out.at("Ti_s").get<double>() == Approx(160.0));
}

TEST_CASE("design simc: a model or rule with no tuning is one error line and exit 2", "[design]") {
  for (const char* args : {"design simc --Kp 0 --tau 10", "design simc --Kp 1 --tau 10 --theta 9",
                           "design simc --Kp 1 --tau 10 --tau-c soon", "design simc --Kp 1", "design"}) {
    INFO(args);
    const auto r = run_cli(args);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Contains("error: "));
  }
}
