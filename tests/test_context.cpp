// The host context: the SDK's typed accessors refuse a missing key, and the
// host's check refuses a context that does not follow its kind's schema.
#include <catch2/catch.hpp>

#include <stdexcept>

#include "arcmas/context.hpp"
#include "plugin/context_check.hpp"

using arcmas::sdk::Context;
using Catch::Matchers::Contains;

namespace {

nlohmann::json signal_info() {
  return {{"T", {{"unit", "degC"}, {"format", ".2f"}}},
          {"C", {{"unit", "ppm"}, {"format", ".1f"}}},
          {"sp_tc_5", {{"unit", ""}, {"format", ".4g"}}}};
}

nlohmann::json mv_info() {
  return {{"u1", {{"unit", "%"}, {"format", ".1f"}, {"min", 0.0}, {"max", 100.0}}},
          {"u2", {{"unit", "kW"}, {"format", ".3g"}, {"min", -5.0}, {"max", 5.0}}}};
}

nlohmann::json operator_context() {
  return {{"name", "tc_5"}, {"seed", 11}, {"sample_period_s", 2.0}, {"period_s", 60.0}, {"mv", "u1"}, {"initial_u", 12.5}, {"signals", {"T", "C", "sp_tc_5"}}, {"signal_info", signal_info()}, {"mv_info", mv_info()}};
}

nlohmann::json arbiter_context() {
  return {{"name", "selector_chain"},
          {"seed", 11},
          {"sample_period_s", 2.0},
          {"period_s", 2.0},
          {"signals", {"T", "C"}},
          {"signal_info", signal_info()},
          {"mv_info", mv_info()},
          {"cvs", {"T", "C"}},
          {"agents", {{{"name", "tc_5"}, {"mv", "u1"}}}},
          {"mvs", {"u1", "u2"}},
          {"initial_mv", {{"u1", 40.0}, {"u2", 0.0}}}};
}

}  // namespace

TEST_CASE("typed accessors read what the host sent") {
  const Context op(operator_context());
  CHECK(op.name() == "tc_5");
  CHECK(op.seed() == 11u);
  CHECK(op.period_s() == 60.0);
  CHECK(op.sample_period_s() == 2.0);
  CHECK(op.mv() == "u1");
  CHECK(op.initial_u() == 12.5);
  CHECK(op.signal_index("sp_tc_5", "sp") == 2);

  const Context arb(arbiter_context());
  REQUIRE(arb.agents().size() == 1);
  CHECK(arb.agents()[0].name == "tc_5");
  CHECK(arb.agents()[0].mv == "u1");
  CHECK(arb.mvs() == std::vector<std::string>{"u1", "u2"});
  CHECK(arb.initial_mv("u1") == 40.0);
  CHECK(arb.signal_info("C").unit == "ppm");
  CHECK(arb.signal_info("T").format == ".2f");
  const auto u2 = op.mv_info("u2");
  CHECK(u2.unit == "kW");
  CHECK(u2.min == -5.0);
  CHECK(u2.span() == 10.0);
}

TEST_CASE("a missing or mistyped context key is an error, not a default") {
  auto ctx = operator_context();
  ctx.erase("initial_u");
  CHECK_THROWS_WITH(Context(ctx).initial_u(), Contains("no 'initial_u'"));
  CHECK_THROWS_WITH(Context(operator_context()).mvs(), Contains("no 'mvs'"));
  CHECK_THROWS_WITH(Context(arbiter_context()).initial_mv("u3"), Contains("initial_mv.u3"));
  ctx = operator_context();
  ctx["period_s"] = "a minute";
  CHECK_THROWS_WITH(Context(ctx).period_s(), Contains("malformed 'period_s'"));
  CHECK_THROWS_WITH(Context(nlohmann::json::object()).signals(), Contains("no 'signals'"));
  CHECK_THROWS_WITH(Context(operator_context()).mv_info("u3"), Contains("mv_info.u3"));
  CHECK_THROWS_WITH(Context(operator_context()).signal_info("x"), Contains("signal_info.x"));
  CHECK_THROWS_WITH(Context(nlohmann::json::object()).mv_info("u1"), Contains("no 'mv_info'"));
}

TEST_CASE("the host's contexts are checked against their kind's schema") {
  CHECK_NOTHROW(arcmas::check_host_context(ARCMAS_KIND_OPERATOR, operator_context(), "rule"));
  CHECK_NOTHROW(arcmas::check_host_context(ARCMAS_KIND_ORCHESTRATOR, arbiter_context(), "selector_chain"));
  CHECK_NOTHROW(arcmas::check_host_context(ARCMAS_KIND_CONTROLLER, arbiter_context(), "cowbarn_arc"));
  CHECK_NOTHROW(arcmas::check_host_context(ARCMAS_KIND_LLM, {{"name", "operator"}, {"seed", 1}}, "emulated"));

  auto missing = operator_context();
  missing.erase("mv");
  CHECK_THROWS_WITH(arcmas::check_host_context(ARCMAS_KIND_OPERATOR, missing, "rule"),
                    Contains("plugin 'rule'") && Contains("definitions/operator") && Contains("'mv'"));
  auto extra = arbiter_context();
  extra["surprise"] = 1;
  CHECK_THROWS_WITH(arcmas::check_host_context(ARCMAS_KIND_ORCHESTRATOR, extra, "selector_chain"),
                    Contains("surprise"));
  CHECK_THROWS_AS(arcmas::check_host_context(ARCMAS_KIND_PLANT, operator_context(), "cowbarn"), std::logic_error);
}

TEST_CASE("without a plant (an architecture validated alone) any signal is accepted and the MV unbounded") {
  auto doc = operator_context();
  doc["signals"] = nlohmann::json::array();
  doc["signal_info"] = nlohmann::json::object();
  doc["mv_info"] = nlohmann::json::object();
  doc["plant_unknown"] = true;
  CHECK_NOTHROW(arcmas::check_host_context(ARCMAS_KIND_OPERATOR, doc, "pi"));
  const Context ctx(doc);
  CHECK_FALSE(ctx.plant_known());
  CHECK(ctx.signal_index("T", "cv") == 0);
  CHECK(ctx.signal_index("sp_x", "sp") == 1);
  CHECK(ctx.signal_index("T", "cv") == 0);
  CHECK(ctx.signals() == std::vector<std::string>{"T", "sp_x"});
  CHECK(ctx.signal_info("anything").format == ".4g");
  const auto mv = ctx.mv_info("u1");
  CHECK(mv.min < -1e300);
  CHECK(mv.max > 1e300);
  CHECK(ctx.initial_mv("u7") == 0.0);
  // With a plant, an unknown name is still an error.
  const Context run(operator_context());
  CHECK(run.plant_known());
  CHECK_THROWS_WITH(run.signal_index("Tx", "cv"), Contains("unknown signal 'Tx'"));
  doc["plant_unknown"] = false;
  CHECK_THROWS(arcmas::check_host_context(ARCMAS_KIND_OPERATOR, doc, "pi"));
}

TEST_CASE("an operator is told whether its record is kept, and without the key it is") {
  auto doc = operator_context();
  CHECK(Context(doc).records_kept());  // not said: kept, and the reply's hash is read
  for (const bool kept : {true, false}) {
    doc["records"] = kept;
    CHECK_NOTHROW(arcmas::check_host_context(ARCMAS_KIND_OPERATOR, doc, "llm"));
    CHECK(Context(doc).records_kept() == kept);
  }
  doc["records"] = 0;
  CHECK_THROWS(arcmas::check_host_context(ARCMAS_KIND_OPERATOR, doc, "llm"));
  CHECK_THROWS_WITH(Context(doc).records_kept(), Contains("'records'"));
}
