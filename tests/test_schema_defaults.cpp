// Defaults are written once, in a JSON Schema's "default"s: sdk::fill_defaults
// puts them into the run document and into every plugin's parameters.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "arcmas/params.hpp"
#include "arcmas/schema_defaults.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/run_config.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"
#include "run/experiment.hpp"
#include "test_support.hpp"

using Catch::Contains;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

json fill(json value, const json& schema) { return sdk::with_defaults(std::move(value), schema); }

const json& run_schema() {
  static const json schema = arcmas::load_schema_file(arcmas::schema_dir() / "run.schema.json");
  return schema;
}

}  // namespace

TEST_CASE("absent keys take the default, present ones keep their value", "[defaults]") {
  const json schema = json::parse(R"({
    "type": "object",
    "properties": {
      "a": {"type": "number", "default": 1.5},
      "b": {"type": "string", "default": "x"},
      "c": {"type": "boolean", "default": false},
      "d": {"type": "array", "default": [1, 2]},
      "e": {"type": "number"}
    }})");
  CHECK(fill(json::object(), schema) == json::parse(R"({"a": 1.5, "b": "x", "c": false, "d": [1, 2]})"));
  CHECK(fill(json{{"a", 7}, {"e", 3}}, schema) ==
        json::parse(R"({"a": 7, "b": "x", "c": false, "d": [1, 2], "e": 3})"));
  // An explicit null is a value the validator judges, not an absent key.
  CHECK(fill(json{{"a", nullptr}}, schema).at("a").is_null());
  // What is not an object has no keys to fill.
  CHECK(fill(json(3), schema) == json(3));
  CHECK(fill(json::array({1}), schema) == json::array({1}));
}

TEST_CASE("defaults beside a $ref or in its target are both found", "[defaults]") {
  const json schema = json::parse(R"({
    "type": "object",
    "properties": {
      "beside": {"$ref": "#/definitions/duration", "default": 60},
      "target": {"$ref": "#/definitions/ten"},
      "chain": {"$ref": "#/definitions/alias"},
      "dangling": {"$ref": "#/definitions/none"},
      "remote": {"$ref": "other.json#/x"}
    },
    "definitions": {
      "duration": {"type": ["number", "string"]},
      "ten": {"type": "number", "default": 10},
      "alias": {"$ref": "#/definitions/ten"}
    }})");
  CHECK(fill(json::object(), schema) == json::parse(R"({"beside": 60, "target": 10, "chain": 10})"));
}

TEST_CASE("nested objects are walked, and created only when nothing is required", "[defaults]") {
  const json schema = json::parse(R"({
    "type": "object",
    "properties": {
      "solver": {"type": "object", "properties": {"rtol": {"type": "number", "default": 1e-7},
                                                  "max_step": {"type": "number"}}},
      "plant": {"type": "object", "required": ["plugin"],
                "properties": {"plugin": {"type": "string"}, "n": {"type": "number", "default": 2}}},
      "empty": {"type": "object", "properties": {"x": {"type": "number"}}},
      "deep": {"properties": {"inner": {"properties": {"k": {"default": "v"}}}}}
    }})");
  CHECK(fill(json::object(), schema) ==
        json::parse(R"({"solver": {"rtol": 1e-7}, "deep": {"inner": {"k": "v"}}})"));
  CHECK(fill(json::parse(R"({"solver": {"max_step": 2}, "plant": {"plugin": "p"}})"), schema) ==
        json::parse(R"({"solver": {"rtol": 1e-7, "max_step": 2}, "plant": {"plugin": "p", "n": 2},
                        "deep": {"inner": {"k": "v"}}})"));
  // A value of the wrong type is left for the validator to report.
  CHECK(fill(json::parse(R"({"solver": "fast"})"), schema).at("solver") == "fast");
}

TEST_CASE("entries of maps and lists get the defaults of their schema", "[defaults]") {
  const json schema = json::parse(R"({
    "type": "object",
    "properties": {
      "noise": {"type": "object",
                "additionalProperties": {"type": "object",
                                         "properties": {"sigma": {"type": "number", "default": 0}}}},
      "agents": {"type": "array", "items": {"$ref": "#/definitions/agent"}},
      "patterned": {"type": "object", "patternProperties": {"^a": {"type": "object"}},
                    "additionalProperties": {"properties": {"z": {"default": 1}}}}
    },
    "definitions": {
      "agent": {"type": "object", "properties": {"period": {"default": "sample"}}}
    }})");
  const json out = fill(json::parse(R"({"noise": {"T": {}, "C": {"sigma": 2}},
                                        "agents": [{"name": "a"}, {"period": 60}],
                                        "patterned": {"b": {}}})"),
                        schema);
  CHECK(out.at("noise") == json::parse(R"({"T": {"sigma": 0}, "C": {"sigma": 2}})"));
  CHECK(out.at("agents") == json::parse(R"([{"name": "a", "period": "sample"}, {"period": 60}])"));
  // With patternProperties the schema for a key is not known here: untouched.
  CHECK(out.at("patterned") == json::parse(R"({"b": {}})"));
  // No map entry is invented where there was none.
  CHECK_FALSE(fill(json::object(), schema).contains("noise"));
}

TEST_CASE("branches of anyOf/oneOf/allOf are not entered", "[defaults]") {
  const json schema = json::parse(R"({
    "type": "object",
    "oneOf": [{"properties": {"a": {"default": 1}}}, {"properties": {"b": {"default": 2}}}],
    "anyOf": [{"properties": {"c": {"default": 3}}}],
    "allOf": [{"properties": {"d": {"default": 4}}}],
    "properties": {"e": {"default": 5}}
  })");
  CHECK(fill(json::object(), schema) == json{{"e", 5}});
}

TEST_CASE("a schema that refers to itself does not create objects without end", "[defaults]") {
  const json schema = json::parse(R"({
    "type": "object",
    "properties": {"child": {"$ref": "#"}, "n": {"default": 1}}
  })");
  const json out = fill(json::object(), schema);
  CHECK(out.at("n") == 1);
  int depth = 0;
  for (const json* v = &out; v->contains("child"); v = &v->at("child")) ++depth;
  CHECK(depth <= sdk::detail::kMaxDefaultsDepth);
  const json cyclic = json::parse(R"({"properties": {"x": {"$ref": "#/definitions/a"}},
                                      "definitions": {"a": {"$ref": "#/definitions/b"},
                                                      "b": {"$ref": "#/definitions/a"}}})");
  CHECK(fill(json::object(), cyclic) == json::object());
}

TEST_CASE("Params::with_defaults keeps the key prefix", "[defaults][params]") {
  const json schema = json::parse(R"({"properties": {"band": {"type": "number", "default": 1.0}}})");
  const sdk::Params p = sdk::Params(json::object(), "agents.0").with_defaults(schema);
  CHECK(p.number("band") == 1.0);
  CHECK(p.path("band") == "agents.0.band");
}

TEST_CASE("the run schema's defaults fill a minimal run document that still validates", "[defaults][run]") {
  arcmas::Document doc = arcmas::load_yaml_text(
      "scenario: s\narchitecture: a\nduration: 60\nsample_period: 2\n"
      "plant: {plugin: p}\ncontroller: {plugin: c}\n"
      "actuators: {u1: {}}\nnoise: {T: {}}\nmetrics: {m: {kind: max, signal: T}}\n",
      "min.yaml");
  arcmas::validate_against(doc, run_schema());
  sdk::fill_defaults(doc.json, run_schema());
  CHECK_NOTHROW(arcmas::validate_against(doc, run_schema()));
  const json& j = doc.json;
  CHECK(j.at("log_period") == 60);
  CHECK(j.at("warmup") == 0);
  CHECK(j.at("seed") == 0);
  CHECK(j.at("llm_deadline") == 30);
  CHECK(j.at("solver") == json::parse(R"({"method": "arkode_erk", "rtol": 1e-7, "atol": 1e-10,
                                          "initial_step": 0})"));
  // No initial: the assembly takes the plant's nominal or refuses; never a default 0.
  CHECK(j.at("actuators").at("u1") == json::parse(R"({"lag": 0})"));
  CHECK(j.at("noise").at("T") == json{{"sigma", 0}});
  CHECK(j.at("metrics").at("m") == json::parse(R"({"kind": "max", "signal": "T", "threshold": 0, "ref": 0,
                                                   "scale": 1, "on": "truth"})"));
  // Keys whose absence means something of its own stay absent.
  CHECK_FALSE(j.contains("operator_period"));
  CHECK_FALSE(j.contains("record_period"));
  CHECK_FALSE(j.at("solver").contains("max_step"));

  const arcmas::RunConfig c = arcmas::read_run_config(doc);
  CHECK(c.log_period == 60'000'000);
  CHECK(c.solver.method == "arkode_erk");
  CHECK(c.solver.rtol == 1e-7);
  CHECK(c.solver.atol == 1e-10);
  CHECK(c.solver.max_step_s == 2.0);
  CHECK(c.llm_deadline_s == 30.0);
  REQUIRE(c.metrics.size() == 1);
  CHECK(c.metrics[0].scale == 1.0);
  CHECK_FALSE(c.metrics[0].measured);
}

TEST_CASE("build_run_document fills the defaults after the overrides", "[defaults][run]") {
  const auto doc = arcmas::build_run_document(arcmas::test::scenario("case_iib"), arcmas::test::scenario("arc"),
                                              {"solver.rtol=1e-6"}, std::nullopt);
  CHECK(doc.json.at("solver").at("rtol") == 1e-6);
  CHECK(doc.json.at("solver").contains("atol"));
  CHECK(doc.json.at("llm_deadline") == 30);
}

TEST_CASE("a plugin gets its schema's defaults, errors at filled keys are placed at the written params",
          "[defaults][plugin]") {
  arcmas::PluginLoader loader;
  SECTION("a key the user wrote is located at itself") {
    const auto& plant = loader.load("cowbarn", ARCMAS_KIND_PLANT);
    const arcmas::Document doc = arcmas::load_yaml_text("plant:\n  params: {Q_min: 20}\n", "p.yaml");
    const json context = {{"name", "cowbarn"}, {"seed", 11}, {"sample_period_s", 2.0}};
    REQUIRE_THROWS_WITH(arcmas::PlantInstance(plant, doc, "/plant/params", context),
                        "p.yaml:2:12: plant.params.Q_min: Q_max must not be below Q_min");
  }
  SECTION("a key filled from its default is located at the params it belongs to") {
    const auto& arbiter = loader.load("cowbarn_arc", ARCMAS_KIND_CONTROLLER);
    const arcmas::Document doc =
        arcmas::load_yaml_text("controller:\n  plugin: cowbarn_arc\n  params:\n    u_min: 200\n", "c.yaml");
    // A whole arbiter context, as the host builds one (CTest checks every
    // context against schemas/context.schema.json).
    const std::vector<std::string> signals = {"C", "T", "u0", "sp_tc_5", "sp_cc_1000", "sp_tc_20",
                                              "sp_tc_0", "sp_cc_3000", "sp_tc_heater"};
    json signal_info = json::object();
    for (const auto& name : signals) signal_info[name] = {{"unit", ""}, {"format", ".4g"}};
    const json mv = {{"unit", "%"}, {"format", ".4g"}, {"min", 0}, {"max", 100}};
    const json context = {{"name", "cowbarn_arc"},
                          {"seed", 11},
                          {"sample_period_s", 2.0},
                          {"period_s", 2.0},
                          {"signals", signals},
                          {"signal_info", signal_info},
                          {"mv_info", {{"u1", mv}, {"u2", mv}}},
                          {"cvs", {"C", "T"}},
                          {"agents", json::array()},
                          {"mvs", {"u1", "u2"}},
                          {"initial_mv", {{"u1", 0}, {"u2", 0}}}};
    REQUIRE_THROWS_WITH(arcmas::ArbiterInstance(arbiter, doc, "/controller/params", context),
                        "c.yaml:3:3: controller.params.u_max: must not be below u_min");
  }
}

TEST_CASE("the manifest records the resolved configuration, defaults included", "[defaults][run]") {
  arcmas::test::TempDir tmp("defaults-manifest");
  const auto out = tmp.path() / "run";
  const auto r = arcmas::test::run_cli(fmt::format("run {} {} --out {} -q --set duration=60",
                                                   arcmas::test::scenario("case_iib").string(),
                                                   arcmas::test::scenario("arc").string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const json m = json::parse(arcmas::test::read_file(out / "manifest.json"));
  CHECK(m.at("config").at("duration") == 60);
  CHECK(m.at("config").at("llm_deadline") == 30);
  CHECK(m.at("config").at("solver").contains("method"));
}
