// The configuration layer: YAML to JSON with source locations, merging,
// --set overrides, and schema validation with located, readable messages.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "base/errors.hpp"
#include "config/document.hpp"
#include "test_support.hpp"

using arcmas::ConfigError;
using arcmas::Document;
using arcmas::SourceLocation;
using arcmas::SourceMap;
using Catch::Contains;
using nlohmann::json;

namespace {

/** "line:col" of @p pointer in @p doc ("none" when it has no entry). */
std::string where(const Document& doc, const std::string& pointer) {
  const auto loc = doc.map.find(pointer);
  if (!loc) return "none";
  return loc->file + ":" + std::to_string(loc->line) + ":" + std::to_string(loc->column);
}

json schema_file(const std::string& name) {
  return arcmas::load_schema_file(arcmas::test::source_dir() / "schemas" / name);
}

// A small schema in the shape of the real ones, for the message tests.
const json& solver_schema() {
  static const json schema = json::parse(R"({
    "$schema": "http://json-schema.org/draft-07/schema#",
    "type": "object",
    "additionalProperties": false,
    "required": ["duration", "solver"],
    "properties": {
      "duration": {"$ref": "#/definitions/duration"},
      "seed": {"type": "integer", "minimum": 0},
      "solver": {
        "type": "object",
        "additionalProperties": false,
        "properties": {
          "method": {"enum": ["arkode_erk", "cvode_bdf"]},
          "rtol": {"type": "number", "exclusiveMinimum": 0},
          "atol": {"type": "number", "exclusiveMinimum": 0},
          "max_step": {"$ref": "#/definitions/duration"},
          "initial_step": {"$ref": "#/definitions/duration"}
        }
      },
      "agents": {
        "type": "array",
        "items": {
          "type": "object",
          "additionalProperties": false,
          "required": ["name", "kind"],
          "properties": {
            "name": {"type": "string"},
            "kind": {"enum": ["pi", "rule", "llm"]},
            "gain": {"type": "number", "minimum": 0},
            "params": {"type": "object"}
          }
        }
      },
      "tags": {"type": "object", "additionalProperties": {"type": "string"}}
    },
    "definitions": {
      "duration": {
        "description": "a duration such as '10 s'",
        "type": ["number", "string"],
        "pattern": "^\\s*[0-9.]+\\s*(ms|s|min|h)?\\s*$"
      }
    }
  })");
  return schema;
}

}  // namespace

// ---------------------------------------------------------------------------
// Pointers, source maps and messages

TEST_CASE("pointer_to_key renders JSON pointers as dotted keys", "[document]") {
  CHECK(arcmas::pointer_to_key("") == "(document)");
  CHECK(arcmas::pointer_to_key("/duration") == "duration");
  CHECK(arcmas::pointer_to_key("/agents/3/plugin") == "agents[3].plugin");
  CHECK(arcmas::pointer_to_key("/agents/0/params/gains/1") == "agents[0].params.gains[1]");
  CHECK(arcmas::pointer_to_key("/a~1b/c~0d") == "a/b.c~d");
  CHECK(arcmas::pointer_to_key("/a~01") == "a~1");
}

TEST_CASE("SourceMap finds the nearest ancestor and erases whole subtrees", "[document]") {
  SourceMap map;
  map.set("", {"f.yaml", 1, 1});
  map.set("/a", {"f.yaml", 2, 1});
  map.set("/a/b", {"f.yaml", 3, 3});
  map.set("/a/b/0", {"f.yaml", 4, 5});
  map.set("/ab", {"f.yaml", 9, 1});

  CHECK(map.find("/a/b/0")->line == 4);
  CHECK(map.find("/a/b/7")->line == 3);   // missing item: its list
  CHECK(map.find("/a/zz/q")->line == 2);  // missing key: nearest ancestor
  CHECK(map.find("/nothing")->line == 1);

  map.erase_below("/a/b");
  CHECK(map.find("/a/b/0")->line == 2);
  CHECK(map.find("/a/b")->line == 2);
  CHECK(map.find("/ab")->line == 9);  // a sibling sharing the prefix stays

  map.erase_below("");
  CHECK_FALSE(map.find("/a").has_value());
}

TEST_CASE("locate prefixes file:line:col and the key", "[document]") {
  SourceMap map;
  map.set("", {"s.yaml", 1, 1});
  map.set("/solver", {"s.yaml", 4, 1});
  map.set("/solver/rtol", {"s.yaml", 5, 3});
  map.set("/seed", {"--set seed=1", 0, 0});

  CHECK(arcmas::locate(map, "/solver/rtol", "bad") == "s.yaml:5:3: solver.rtol: bad");
  CHECK(arcmas::locate(map, "/solver/atol", "missing") == "s.yaml:4:1: solver.atol: missing");
  CHECK(arcmas::locate(map, "/seed", "bad") == "--set seed=1: seed: bad");
  CHECK(arcmas::locate(SourceMap{}, "/x", "bad") == "x: bad");
}

// ---------------------------------------------------------------------------
// Loading YAML

TEST_CASE("plain scalars are typed, quoted scalars stay strings", "[document][yaml]") {
  const Document doc = arcmas::load_yaml_text(
      "bools: [true, false, True, FALSE]\n"
      "nulls: [null, ~, Null, ]\n"
      "empty:\n"
      "ints: [0, -3, +4, 6000, 0x1F, 0o17]\n"
      "floats: [1.5, 1e-7, .5, -2.5E3, 5.]\n"
      "strings: [yes, off, 1_000, 10 s, abc]\n"
      "quoted: ['true', \"6000\", '', \"null\", '1e-7']\n"
      "tagged: !!str 42\n"
      "block: |\n"
      "  12\n",
      "typing.yaml");
  const json& j = doc.json;

  CHECK(j["bools"] == json::parse("[true, false, true, false]"));
  CHECK(j["nulls"] == json::parse("[null, null, null]"));  // "[a, ]" has no empty last item
  CHECK(j["empty"].is_null());

  CHECK(j["ints"] == json::parse("[0, -3, 4, 6000, 31, 15]"));
  for (const auto& v : j["ints"]) CHECK(v.is_number_integer());

  for (const auto& v : j["floats"]) CHECK(v.is_number_float());
  CHECK(j["floats"][0].get<double>() == 1.5);
  CHECK(j["floats"][1].get<double>() == 1e-7);
  CHECK(j["floats"][2].get<double>() == 0.5);
  CHECK(j["floats"][3].get<double>() == -2500.0);
  CHECK(j["floats"][4].get<double>() == 5.0);

  CHECK(j["strings"] == json::parse(R"(["yes", "off", "1_000", "10 s", "abc"])"));
  CHECK(j["quoted"] == json::parse(R"(["true", "6000", "", "null", "1e-7"])"));
  CHECK(j["tagged"] == "42");
  CHECK(j["block"] == "12\n");
}

TEST_CASE("special floats and very large numbers", "[document][yaml]") {
  const Document doc = arcmas::load_yaml_text("a: [.inf, -.inf, .nan, 12345678901234567890, 1e999]\n", "f.yaml");
  const json& a = doc.json["a"];
  CHECK(std::isinf(a[0].get<double>()));
  CHECK(a[1].get<double>() < 0);
  CHECK(std::isnan(a[2].get<double>()));
  CHECK(a[3].is_number_unsigned());
  CHECK(a[4] == "1e999");  // out of range for a double: left as written
}

TEST_CASE("every node's pointer maps to where it was written", "[document][yaml]") {
  const Document doc = arcmas::load_yaml_text(
      "# a comment\n"
      "scenario: demo\n"
      "solver:\n"
      "  rtol: 1e-6\n"
      "  method: cvode_bdf\n"
      "agents:\n"
      "  - name: a1\n"
      "    mv: Q\n"
      "  -   name: a2\n"
      "list: [10, 20,  30]\n"
      "\"a/b\": {x~y: 1}\n",
      "loc.yaml");
  CHECK(where(doc, "") == "loc.yaml:2:1");
  CHECK(where(doc, "/scenario") == "loc.yaml:2:1");
  CHECK(where(doc, "/solver") == "loc.yaml:3:1");
  CHECK(where(doc, "/solver/rtol") == "loc.yaml:4:3");
  CHECK(where(doc, "/solver/method") == "loc.yaml:5:3");
  CHECK(where(doc, "/agents") == "loc.yaml:6:1");
  CHECK(where(doc, "/agents/0") == "loc.yaml:7:5");
  CHECK(where(doc, "/agents/0/name") == "loc.yaml:7:5");
  CHECK(where(doc, "/agents/0/mv") == "loc.yaml:8:5");
  CHECK(where(doc, "/agents/1") == "loc.yaml:9:7");
  CHECK(where(doc, "/list/0") == "loc.yaml:10:8");
  CHECK(where(doc, "/list/2") == "loc.yaml:10:17");
  CHECK(where(doc, "/a~1b/x~0y") == "loc.yaml:11:9");
  CHECK(doc.json["a/b"]["x~y"] == 1);
}

TEST_CASE("malformed YAML names file:line:col and yaml-cpp's message", "[document][yaml]") {
  REQUIRE_THROWS_AS(arcmas::load_yaml_text("a:\n  b: 1\n   c: 2\n", "bad.yaml"), ConfigError);
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a:\n  b: 1\n   c: 2\n", "bad.yaml"),
                      Contains("bad.yaml:3:5: illegal map value"));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a: 1\nb: [1, 2\n", "flow.yaml"),
                      Contains("flow.yaml:3:1: end of sequence flow not found"));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a: 1\n- b\n", "mixed.yaml"), Contains("mixed.yaml:2:1: "));
}

TEST_CASE("duplicate keys are an error at the second occurrence", "[document][yaml]") {
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a: 1\nb:\n  c: 1\n  x: 2\n  c: 3\n", "dup.yaml"),
                      Contains("dup.yaml:5:3: b.c: duplicate key 'c'") && Contains("first given at line 3, column 3"));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("x: 1\nx: 2\n", "top.yaml"), Contains("top.yaml:2:1: x: duplicate key 'x'"));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("l:\n  - {p: 1, p: 2}\n", "flow.yaml"),
                      Contains("flow.yaml:2:12: l[0].p: duplicate key 'p'"));
}

TEST_CASE("keys must be scalars, one document per file and no cyclic aliases", "[document][yaml]") {
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("ok: 1\nsub:\n  [1, 2]: x\n", "k.yaml"),
                      Contains("k.yaml:3:3: sub: mapping keys must be plain scalars"));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a: 1\n---\nb: 2\n", "two.yaml"),
                      Contains("two.yaml:3:1: expected a single YAML document"));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a: &x [*x]\n", "cyc.yaml"), Contains("cyc.yaml:1:4: a[0]: an alias"));
  // Aliases that are not cyclic are fine.
  const Document doc = arcmas::load_yaml_text("base: &b {k: 1}\ncopy: *b\n", "alias.yaml");
  CHECK(doc.json["copy"]["k"] == 1);
}

TEST_CASE("input on which the YAML parser makes no progress ends, located", "[document][yaml]") {
  // yaml-cpp 0.7 reads a leading ',' as empty documents without end (found
  // by the libFuzzer harness, tests/fuzz/libfuzzer).
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text(",", "c.yaml"),
                      "c.yaml:1:1: the YAML parser makes no progress from here; expected valid YAML");
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("# a comment\n,  Ti: 334 s}\n", "c.yaml"), Contains("c.yaml:2:1: "));
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text("a: 1\n---\n,\n", "c.yaml"),
                      Contains("c.yaml:3:1: expected a single YAML document"));
}

TEST_CASE("empty documents are empty maps", "[document][yaml]") {
  CHECK(arcmas::load_yaml_text("", "e.yaml").json == json::object());
  CHECK(arcmas::load_yaml_text("# only a comment\n", "e.yaml").json == json::object());
  CHECK(where(arcmas::load_yaml_text("", "e.yaml"), "/missing") == "e.yaml:1:1");
}

TEST_CASE("load_yaml_file reads files and names the path as given", "[document][yaml]") {
  arcmas::test::TempDir dir("document");
  const auto path = dir.path() / "s.yaml";
  arcmas::test::write_file(path, "duration: 10\nsolver:\n  rtol: x\n");
  const Document doc = arcmas::load_yaml_file(path);
  CHECK(doc.json["duration"] == 10);
  CHECK(where(doc, "/solver/rtol") == path.string() + ":3:3");

  const auto missing = dir.path() / "nope.yaml";
  REQUIRE_THROWS_AS(arcmas::load_yaml_file(missing), ConfigError);
  REQUIRE_THROWS_WITH(arcmas::load_yaml_file(missing), Contains(missing.string() + ": cannot open file"));

  arcmas::test::write_file(dir.path() / "bad.yaml", "a: [1\n");
  REQUIRE_THROWS_WITH(arcmas::load_yaml_file(dir.path() / "bad.yaml"),
                      Contains((dir.path() / "bad.yaml").string() + ":2:1: "));
}

// ---------------------------------------------------------------------------
// Merging

TEST_CASE("merge_into merges maps deeply and replaces lists and scalars", "[document][merge]") {
  Document base = arcmas::load_yaml_text(
      "scenario: s\n"
      "solver:\n"
      "  rtol: 1e-6\n"
      "  atol: 1e-9\n"
      "list: [1, 2, 3]\n"
      "plant:\n"
      "  params: {a: 1}\n",
      "base.yaml");
  const Document overlay = arcmas::load_yaml_text(
      "solver:\n"
      "  rtol: 1e-4\n"
      "list: [9]\n"
      "plant: 5\n"
      "architecture: arch\n",
      "over.yaml");
  arcmas::merge_into(base, overlay);

  const json expected = json::parse(R"({
    "scenario": "s",
    "solver": {"rtol": 1e-4, "atol": 1e-9},
    "list": [9],
    "plant": 5,
    "architecture": "arch"
  })");
  CHECK(base.json == expected);

  // Kept values keep their locations, replaced ones take the overlay's.
  CHECK(where(base, "/scenario") == "base.yaml:1:1");
  CHECK(where(base, "/solver/atol") == "base.yaml:4:3");
  CHECK(where(base, "/solver/rtol") == "over.yaml:2:3");
  CHECK(where(base, "/list/0") == "over.yaml:3:8");
  CHECK(where(base, "/architecture") == "over.yaml:5:1");
  // Entries of the replaced subtrees are gone: the old list's third item and
  // the old plant's params now resolve to the overlay's values.
  CHECK(where(base, "/list/2") == "over.yaml:3:1");
  CHECK(where(base, "/plant/params/a") == "over.yaml:4:1");
}

TEST_CASE("merge_into replaces a map by a scalar and a scalar by a map", "[document][merge]") {
  Document base = arcmas::load_yaml_text("a: {b: 1}\nc: 2\n", "base.yaml");
  const Document overlay = arcmas::load_yaml_text("a: null\nc:\n  d: 3\n", "over.yaml");
  arcmas::merge_into(base, overlay);
  CHECK(base.json == json::parse(R"({"a": null, "c": {"d": 3}})"));
  CHECK(where(base, "/a/b") == "over.yaml:1:1");
  CHECK(where(base, "/c/d") == "over.yaml:3:3");
}

// ---------------------------------------------------------------------------
// Overrides

TEST_CASE("apply_override reads the value as YAML", "[document][override]") {
  Document doc = arcmas::load_yaml_text(
      "duration: 100\n"
      "agents:\n"
      "  - name: a1\n"
      "    params: {Kc: 1}\n"
      "  - name: a2\n",
      "s.yaml");

  arcmas::apply_override(doc, "duration=6000");
  CHECK(doc.json["duration"] == 6000);
  CHECK(doc.json["duration"].is_number_integer());
  CHECK(where(doc, "/duration") == "--set duration=6000:0:0");
  CHECK(arcmas::locate(doc.map, "/duration", "bad") == "--set duration=6000: duration: bad");

  arcmas::apply_override(doc, "duration=\"6000\"");
  CHECK(doc.json["duration"] == "6000");

  arcmas::apply_override(doc, "duration=10 min");
  CHECK(doc.json["duration"] == "10 min");

  arcmas::apply_override(doc, "agents.0.params.Kc=2.5");
  CHECK(doc.json["agents"][0]["params"]["Kc"] == 2.5);
  CHECK(where(doc, "/agents/0/params/Kc") == "--set agents.0.params.Kc=2.5:0:0");
  CHECK(where(doc, "/agents/0/name") == "s.yaml:3:5");  // untouched siblings keep theirs

  arcmas::apply_override(doc, "agents.1.name=b2");
  CHECK(doc.json["agents"][1]["name"] == "b2");

  arcmas::apply_override(doc, "list=[1, 2]");
  CHECK(doc.json["list"] == json::parse("[1, 2]"));
  CHECK(where(doc, "/list/1") == "--set list=[1, 2]:0:0");

  arcmas::apply_override(doc, "solver={rtol: 1e-5, method: cvode_bdf}");
  CHECK(doc.json["solver"] == json::parse(R"({"rtol": 1e-5, "method": "cvode_bdf"})"));

  arcmas::apply_override(doc, "flag=true");
  CHECK(doc.json["flag"] == true);
  arcmas::apply_override(doc, "nothing=");
  CHECK(doc.json["nothing"].is_null());
  arcmas::apply_override(doc, "text=a=b");  // only the first '=' splits
  CHECK(doc.json["text"] == "a=b");
}

TEST_CASE("apply_override creates missing maps and replaces whole subtrees", "[document][override]") {
  Document doc = arcmas::load_yaml_text("plant:\n  params: {a: 1, b: [1, 2]}\nsolver:\n", "s.yaml");

  arcmas::apply_override(doc, "noise.T_air.sigma=0.1");
  CHECK(doc.json["noise"] == json::parse(R"({"T_air": {"sigma": 0.1}})"));
  CHECK(where(doc, "/noise") == "--set noise.T_air.sigma=0.1:0:0");
  CHECK(where(doc, "/noise/T_air") == "--set noise.T_air.sigma=0.1:0:0");

  arcmas::apply_override(doc, "solver.rtol=1e-3");  // "solver:" was null
  CHECK(doc.json["solver"]["rtol"] == 1e-3);

  arcmas::apply_override(doc, "plant.params=7");
  CHECK(doc.json["plant"]["params"] == 7);
  CHECK(where(doc, "/plant/params/b/1") == "--set plant.params=7:0:0");
  CHECK(where(doc, "/plant") == "s.yaml:1:1");
}

TEST_CASE("apply_override reaches a list's item by its name, and every item or value with *", "[document][override]") {
  Document doc = arcmas::load_yaml_text(
      "agents:\n"
      "  - {name: tc_5, params: {pb: 1}}\n"
      "  - {name: cc_1000, params: {pb: 1}}\n"
      "  - {name: tc_20}\n"
      "backends:\n"
      "  fast: {timeout: 5}\n"
      "  slow: {timeout: 50}\n"
      "empty: []\n"
      "plain: [1, 2]\n",
      "s.yaml");
  arcmas::apply_override(doc, "agents.cc_1000.params.pb=2");
  CHECK(doc.json["agents"][1]["params"]["pb"] == 2);
  CHECK(doc.json["agents"][0]["params"]["pb"] == 1);
  CHECK(where(doc, "/agents/1/params/pb") == "--set agents.cc_1000.params.pb=2:0:0");

  // Every agent, those without params among them (created, as for an index).
  arcmas::apply_override(doc, "agents.*.params.rate_max=5");
  for (std::size_t i = 0; i < 3; ++i) CHECK(doc.json["agents"][i]["params"]["rate_max"] == 5);
  CHECK(doc.json["agents"][1]["params"]["pb"] == 2);  // siblings stay
  CHECK(where(doc, "/agents/2/params/rate_max") == "--set agents.*.params.rate_max=5:0:0");

  // A map's values.
  arcmas::apply_override(doc, "backends.*.timeout=9");
  CHECK(doc.json["backends"] == json::parse(R"({"fast": {"timeout": 9}, "slow": {"timeout": 9}})"));

  // An index still works; a name needs items with names.
  arcmas::apply_override(doc, "agents.2.name=tc_25");
  CHECK(doc.json["agents"][2]["name"] == "tc_25");
  const json before = doc.json;
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "agents.tc_20.params.pb=3"),
                      Contains("'agents' has no item named 'tc_20'; expected an index or one of tc_5, cc_1000, tc_25"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "plain.first=3"),
                      Contains("'plain' is a list whose items have no names; expected an index, not 'first'"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "empty.*.x=3"), Contains("'empty' is an empty list; '*' matches nothing"));
  // A failure anywhere changes nothing, not even the places reached before it.
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "agents.*.params.pb.x=1"), Contains("is number, not a map or list"));
  CHECK(doc.json == before);
}

TEST_CASE("apply_override rejects malformed assignments", "[document][override]") {
  Document doc = arcmas::load_yaml_text("duration: 1\nagents:\n  - {name: a}\n", "s.yaml");
  REQUIRE_THROWS_AS(arcmas::apply_override(doc, "duration"), ConfigError);
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "duration"), Contains("--set duration: expected key=value"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "=5"), Contains("--set =5: expected key=value"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "a..b=5"), Contains("--set a..b=5: empty name"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "agents.1.name=x"),
                      Contains("--set agents.1.name=x: index 1 is past the end of 'agents' (1 items)"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "agents.first=x"),
                      Contains("--set agents.first=x: 'agents' has no item named 'first'; expected an index or one of a"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "agents.0.name.*=x"),
                      Contains("--set agents.0.name.*=x: 'agents.0.name' is string, not a map or list"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "duration.unit=s"),
                      Contains("--set duration.unit=s: 'duration' is number"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "list=[1, 2"), Contains("--set list=[1, 2: value does not parse"));
  REQUIRE_THROWS_WITH(arcmas::apply_override(doc, "m={a: 1, a: 2}"), Contains("duplicate key 'a'"));
  // A failed override changes nothing.
  CHECK(doc.json == json::parse(R"({"duration": 1, "agents": [{"name": "a"}]})"));
}

// ---------------------------------------------------------------------------
// Validation messages

TEST_CASE("an unknown key lists the allowed keys and is reported at the key", "[document][schema]") {
  const Document doc = arcmas::load_yaml_text(
      "duration: 10\n"
      "solver:\n"
      "  rtol: 1e-6\n"
      "  rtoll: 1e-6\n",
      "u.yaml");
  REQUIRE_THROWS_AS(arcmas::validate_against(doc, solver_schema()), ConfigError);
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, solver_schema()),
                      Contains("u.yaml:4:3: solver.rtoll: unknown key 'rtoll'; "
                               "expected one of atol, initial_step, max_step, method, rtol"));
}

TEST_CASE("of several unknown keys the first in the file is reported", "[document][schema]") {
  const Document doc = arcmas::load_yaml_text("zeta: 1\nduration: 10\nsolver: {}\nalpha: 2\n", "u.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, solver_schema()),
                      Contains("u.yaml:1:1: zeta: unknown key 'zeta'; expected one of agents, duration, seed, solver, tags"));
}

TEST_CASE("a missing key is reported at its parent", "[document][schema]") {
  const Document top = arcmas::load_yaml_text("# header\nsolver: {}\n", "m.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(top, solver_schema()),
                      Contains("m.yaml:2:1: (document): missing required key 'duration'"));

  const Document nested = arcmas::load_yaml_text(
      "duration: 1\n"
      "solver: {}\n"
      "agents:\n"
      "  - {name: a, kind: pi}\n"
      "  - name: b\n",
      "m.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(nested, solver_schema()),
                      Contains("m.yaml:5:5: agents[1]: missing required key 'kind'"));
}

TEST_CASE("a wrong type names the expected type and the value", "[document][schema]") {
  const Document doc = arcmas::load_yaml_text("duration: 1\nsolver:\n  rtol: \"1e-6\"\n", "t.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, solver_schema()),
                      Contains("t.yaml:3:3: solver.rtol: expected number, got \"1e-6\""));

  const Document seed = arcmas::load_yaml_text("duration: 1\nsolver: {}\nseed: 1.5\n", "t.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(seed, solver_schema()),
                      Contains("t.yaml:3:1: seed: expected integer, got 1.5"));

  const Document dur = arcmas::load_yaml_text("duration: [1]\nsolver: {}\n", "t.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(dur, solver_schema()),
                      Contains("t.yaml:1:1: duration: expected number or string, got [1]"));

  const Document list = arcmas::load_yaml_text("duration: 1\nsolver: []\n", "t.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(list, solver_schema()),
                      Contains("t.yaml:2:1: solver: expected object, got []"));
}

TEST_CASE("an enum failure lists the allowed values", "[document][schema]") {
  const Document doc = arcmas::load_yaml_text(
      "duration: 1\n"
      "solver: {method: rk4}\n"
      "agents:\n"
      "  - name: a\n"
      "    kind: pii\n",
      "e.yaml");
  // Both are wrong; the deeper one is reported.
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, solver_schema()),
                      Contains("e.yaml:5:5: agents[0].kind: 'pii' is not one of pi, rule, llm"));

  const Document method = arcmas::load_yaml_text("duration: 1\nsolver: {method: rk4}\n", "e.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(method, solver_schema()),
                      Contains("e.yaml:2:10: solver.method: 'rk4' is not one of arkode_erk, cvode_bdf"));
}

TEST_CASE("a number out of range names the bound", "[document][schema]") {
  const Document neg = arcmas::load_yaml_text("duration: 1\nsolver: {}\nseed: -3\n", "n.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(neg, solver_schema()),
                      Contains("n.yaml:3:1: seed: -3 is less than the minimum 0"));

  const Document zero = arcmas::load_yaml_text("duration: 1\nsolver:\n  atol: 0\n", "n.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(zero, solver_schema()),
                      Contains("n.yaml:3:3: solver.atol: 0 must be greater than 0 (exclusive minimum)"));

  const Document gain = arcmas::load_yaml_text("duration: 1\nsolver: {}\nagents: [{name: a, kind: pi, gain: -0.5}]\n",
                                               "n.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(gain, solver_schema()),
                      Contains("n.yaml:3:30: agents[0].gain: -0.5 is less than the minimum 0"));
}

TEST_CASE("a pattern failure uses the schema's description", "[document][schema]") {
  const Document doc = arcmas::load_yaml_text("duration: 5 weeks\nsolver: {}\n", "p.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, solver_schema()),
                      Contains("p.yaml:1:1: duration: expected a duration such as '10 s', got \"5 weeks\""));
}

TEST_CASE("map keys that look like indices stay keys", "[document][schema]") {
  const Document doc = arcmas::load_yaml_text("duration: 1\nsolver: {}\ntags:\n  \"0\": ok\n  \"1\": 2\n", "k.yaml");
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, solver_schema()),
                      Contains("k.yaml:5:3: tags[1]: expected string, got 2"));
}

TEST_CASE("validate_against can check one subtree, located in the whole document", "[document][schema]") {
  const json params_schema = json::parse(R"({
    "type": "object",
    "additionalProperties": false,
    "required": ["Kc"],
    "properties": {"Kc": {"type": "number"}, "Ti": {"type": "number", "exclusiveMinimum": 0}}
  })");
  const Document doc = arcmas::load_yaml_text(
      "agents:\n"
      "  - name: a\n"
      "    params: {Kc: 1, Ti: 10}\n"
      "  - name: b\n"
      "    params:\n"
      "      Kc: 1\n"
      "      Tii: 10\n"
      "  - name: c\n"
      "    params: {Ti: 5}\n",
      "sub.yaml");
  CHECK_NOTHROW(arcmas::validate_against(doc, params_schema, "/agents/0/params"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, params_schema, "/agents/1/params"),
                      Contains("sub.yaml:7:7: agents[1].params.Tii: unknown key 'Tii'; expected one of Kc, Ti"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(doc, params_schema, "/agents/2/params"),
                      Contains("sub.yaml:9:5: agents[2].params: missing required key 'Kc'"));
}

TEST_CASE("a oneOf told apart by keys reports what is wrong in the form the keys choose", "[document][schema]") {
  // Stages as a keyed oneOf: each form is an object with one key of its own.
  const json schema = json::parse(R"({
    "type": "object",
    "properties": {"stages": {"type": "array", "items": {"$ref": "#/definitions/stage"}}},
    "definitions": {
      "stage": {"oneOf": [
        {"type": "object", "required": ["clip"], "additionalProperties": false,
         "properties": {"clip": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}}},
        {"type": "object", "required": ["limit"], "additionalProperties": false,
         "properties": {"limit": {"type": "number", "exclusiveMinimum": 0}}},
        {"type": "object", "required": ["init"], "additionalProperties": false,
         "properties": {"init": {"type": "string"}}}
      ]}
    }
  })");
  auto error_of = [&](const std::string& stages) {
    const Document doc = arcmas::load_yaml_text("stages: " + stages + "\n", "k.yaml");
    try {
      arcmas::validate_against(doc, schema);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("<valid>");
  };
  CHECK(error_of("[{init: u0}, {limit: 10}, {clip: [0, 100]}]") == "<valid>");
  // Not "unknown key 'limit'", which the other two forms would say.
  CHECK(error_of("[{init: u0}, {limit: -10}]") == "k.yaml:1:23: stages[1].limit: -10 must be greater than 0 (exclusive minimum)");
  CHECK_THAT(error_of("[{limit: ten}]"), Contains("stages[0].limit: expected number, got \"ten\""));
  CHECK_THAT(error_of("[{clip: [0]}]"), Contains("stages[0].clip: ") && Contains("at least 2 items"));
  // A key of the chosen form's own is still unknown there.
  CHECK_THAT(error_of("[{limit: 10, extra: 1}]"), Contains("stages[0].extra: unknown key 'extra'"));
  // No form's keys: the forms are listed, as before.
  CHECK_THAT(error_of("[{lmit: 10}]"), Contains("stages[0].lmit: unknown key 'lmit'; expected one of clip, init, limit"));
}

TEST_CASE("a schema that does not parse is a ConfigError naming the file", "[document][schema]") {
  arcmas::test::TempDir dir("schema");
  arcmas::test::write_file(dir.path() / "bad.json", "{\"type\": \"object\",,}");
  REQUIRE_THROWS_WITH(arcmas::load_schema_file(dir.path() / "bad.json"),
                      Contains((dir.path() / "bad.json").string() + ": schema does not parse: "));
  REQUIRE_THROWS_WITH(arcmas::load_schema_file(dir.path() / "none.json"), Contains(": cannot open file"));
}

// ---------------------------------------------------------------------------
// The engine's schemas

namespace {

const char* const kMinimalScenario =
    "scenario: minimal\n"
    "duration: 1 h\n"
    "sample_period: 10 s\n"
    "plant:\n"
    "  plugin: tank\n";

const char* const kMinimalArchitecture =
    "architecture: single_pi\n"
    "controller:\n"
    "  plugin: pi\n";

Document scenario_with(const std::string& extra) {
  return arcmas::load_yaml_text(std::string(kMinimalScenario) + extra, "scn.yaml");
}

Document architecture_with(const std::string& extra) {
  return arcmas::load_yaml_text(std::string(kMinimalArchitecture) + extra, "arch.yaml");
}

}  // namespace

TEST_CASE("the three schemas parse and accept minimal documents", "[document][schemas]") {
  const json scenario = schema_file("scenario.schema.json");
  const json architecture = schema_file("architecture.schema.json");
  const json run = schema_file("run.schema.json");
  for (const json* s : {&scenario, &architecture, &run}) {
    CHECK((*s)["$schema"] == "http://json-schema.org/draft-07/schema#");
    CHECK((*s)["additionalProperties"] == false);
    CHECK((*s)["definitions"].contains("duration"));
    CHECK((*s)["definitions"].contains("profile"));
  }

  CHECK_NOTHROW(arcmas::validate_against(scenario_with(""), scenario));
  CHECK_NOTHROW(arcmas::validate_against(architecture_with(""), architecture));

  Document merged = scenario_with("");
  arcmas::merge_into(merged, architecture_with(""));
  CHECK_NOTHROW(arcmas::validate_against(merged, run));
  arcmas::apply_override(merged, "duration=6000");
  CHECK_NOTHROW(arcmas::validate_against(merged, run));
}

TEST_CASE("the run schema allows exactly the keys of scenario and architecture", "[document][schemas]") {
  const json scenario = schema_file("scenario.schema.json");
  const json architecture = schema_file("architecture.schema.json");
  const json run = schema_file("run.schema.json");
  for (const json* part : {&scenario, &architecture}) {
    for (const auto& [key, value] : (*part)["properties"].items()) {
      INFO("property " << key);
      CHECK(run["properties"][key] == value);
    }
    for (const auto& [key, value] : (*part)["definitions"].items()) {
      INFO("definition " << key);
      CHECK(run["definitions"][key] == value);
    }
    for (const auto& key : (*part)["required"]) CHECK(std::find(run["required"].begin(), run["required"].end(), key) != run["required"].end());
  }
  CHECK(run["properties"].size() ==
        scenario["properties"].size() + architecture["properties"].size() - 2);  // description, plugin_path
  CHECK(run["oneOf"] == architecture["oneOf"]);
}

TEST_CASE("a full scenario and a full architecture pass their schemas", "[document][schemas]") {
  const Document scenario = arcmas::load_yaml_text(
      "scenario: full\n"
      "description: everything at once\n"
      "duration: 2 d\n"
      "sample_period: 10 s\n"
      "operator_period: 15 min\n"
      "record_period: 60\n"
      "log_period: 5 min\n"
      "seed: 42\n"
      "warmup: 1 h\n"
      "solver: {method: cvode_bdf, rtol: 1e-6, atol: 1e-8, max_step: 30 s, initial_step: 0.1}\n"
      "plant:\n"
      "  plugin: barn\n"
      "  params: {P_h: 3000, anything: [1, 2]}\n"
      "  initial: {T_air: 18.5, T_wall: 17}\n"
      "actuators:\n"
      "  Q_heater: {lag: 30 s}\n"
      "noise:\n"
      "  T_air: {sigma: 0.05}\n"
      "disturbances:\n"
      "  T_out: {knots: [[0, -5], [12 h, 3], [1 d, -5]], repeat: 1 d}\n"
      "  people: 2\n"
      "  wind: {sum: [{constant: 1}, {pulse: {start: 2 h, duration: 10 min, amplitude: 4}}, 0.5]}\n"
      "schedules:\n"
      "  T_set: {steps: [[0, 18], [6 h, 20]]}\n"
      "  occupancy: {staircase: {step: 1 h, levels: [0, 1, 1, 0]}, repeat: 4 h}\n"
      "metrics:\n"
      "  too_cold: {kind: time_below, signal: T_air, threshold: 16}\n"
      "  heat: {kind: energy, mv: Q_heater, power: /plant/params/P_h}\n"
      "  flips: {kind: mode_flips, agent: supervisor, on: measured, period: 1 h}\n"
      "  on_time: {kind: switches, mv: Q_heater, on: truth, power: 3000, scale: 1, ref: 0}\n"
      "plugin_path: [./plugins]\n",
      "full.yaml");
  CHECK_NOTHROW(arcmas::validate_against(scenario, schema_file("scenario.schema.json")));

  const Document architecture = arcmas::load_yaml_text(
      "architecture: chain\n"
      "description: two agents and a selector\n"
      "plugin_path: [./more]\n"
      "agents:\n"
      "  - {name: heat_pi, plugin: pi, mv: Q_heater, period: sample, params: {Kc: 1}}\n"
      "  - {name: _llm2, plugin: llm, mv: Q_heater, period: 15 min, log_period: 1 h}\n"
      "orchestrator: {plugin: selector_chain, period: operator, params: {}}\n"
      "supervisor: {plugin: watchdog, rate_window: 60, params: {}}\n"
      "llm_backends:\n"
      "  local: {plugin: ollama, url: 'http://localhost', model: small, temperature: 0}\n",
      "full-arch.yaml");
  CHECK_NOTHROW(arcmas::validate_against(architecture, schema_file("architecture.schema.json")));

  Document run = scenario;
  arcmas::merge_into(run, architecture);
  CHECK_NOTHROW(arcmas::validate_against(run, schema_file("run.schema.json")));
}

TEST_CASE("the scenario schema rejects unknown keys and bad values readably", "[document][schemas]") {
  const json schema = schema_file("scenario.schema.json");
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("solver:\n  rtoll: 1e-6\n"), schema),
                      Contains("scn.yaml:7:3: solver.rtoll: unknown key 'rtoll'; "
                               "expected one of atol, initial_step, max_step, method, rtol"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("durations: 5\n"), schema),
                      Contains("scn.yaml:6:1: durations: unknown key 'durations'; expected one of actuators, "));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(arcmas::load_yaml_text("scenario: s\nsample_period: 1\nplant: {plugin: p}\n", "scn.yaml"),
                               schema),
      Contains("scn.yaml:1:1: (document): missing required key 'duration'"));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(
          arcmas::load_yaml_text("scenario: s\nduration: -5\nsample_period: 1\nplant: {plugin: p}\n", "scn.yaml"), schema),
      Contains("scn.yaml:2:1: duration: -5 must be greater than 0 (exclusive minimum)"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("noise:\n  T_air: {sigma: -0.1}\n"), schema),
                      Contains("scn.yaml:7:11: noise.T_air.sigma: -0.1 is less than the minimum 0"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("seed: -1\n"), schema),
                      Contains("scn.yaml:6:1: seed: -1 is less than the minimum 0"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("warmup: 5 weeks\n"), schema),
                      Contains("scn.yaml:6:1: warmup: expected a duration") && Contains("got \"5 weeks\""));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("metrics:\n  m: {kind: mean}\n"), schema),
                      Contains("scn.yaml:7:7: metrics.m.kind: 'mean' is not one of time_above, time_below, "));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("metrics:\n  m: {signal: T}\n"), schema),
                      Contains("scn.yaml:7:3: metrics.m: missing required key 'kind'"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("plant_path: []\n"), schema),
                      Contains("unknown key 'plant_path'"));
}

TEST_CASE("profile errors say what a profile may be", "[document][schemas]") {
  const json schema = schema_file("scenario.schema.json");
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("disturbances:\n  d: {repeat: 1 h}\n"), schema),
                      Contains("scn.yaml:7:3: disturbances.d: expected one of the keys constant, staircase, knots, "
                               "steps, pulse, sum"));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(scenario_with("disturbances:\n  d: {constant: 1, knots: [[0, 1]]}\n"), schema),
      Contains("scn.yaml:7:3: disturbances.d: keys 'constant', 'knots' cannot be used together"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("disturbances:\n  d: {constnt: 1}\n"), schema),
                      Contains("scn.yaml:7:7: disturbances.d.constnt: unknown key 'constnt'; expected one of constant, "
                               "knots, pulse, repeat, staircase, steps, sum"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("disturbances:\n  d: warm\n"), schema),
                      Contains("scn.yaml:7:3: disturbances.d: expected a profile") && Contains("got \"warm\""));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(scenario_with("schedules:\n  s: {sum: [1, {constant: high}]}\n"), schema),
      Contains("scn.yaml:7:17: schedules.s.sum[1].constant: expected number, got \"high\""));
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with("schedules:\n  s: {knots: [[0, 1], [5]]}\n"), schema),
                      Contains("scn.yaml:7:23: schedules.s.knots[1]: expected a [time, value] pair with at least 2 items"));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(scenario_with("schedules:\n  s: {pulse: {start: 1, amplitude: 2}}\n"), schema),
      Contains("scn.yaml:7:7: schedules.s.pulse: missing required key 'duration'"));
}

TEST_CASE("the architecture schema rejects unknown keys and bad values readably", "[document][schemas]") {
  const json schema = schema_file("architecture.schema.json");
  REQUIRE_THROWS_WITH(arcmas::validate_against(architecture_with("agent: []\n"), schema),
                      Contains("arch.yaml:4:1: agent: unknown key 'agent'; expected one of agents, architecture, "
                               "controller, description, llm_backends, llm_deadline, orchestrator, plugin_path, prompts, supervisor"));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(architecture_with("agents:\n  - {name: a, plugin: pi, mv: Q}\n  - name: 2b\n"
                                                 "    plugin: pi\n    mv: Q\n"),
                               schema),
      Contains("arch.yaml:6:5: agents[1].name: expected an identifier") && Contains("got \"2b\""));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(architecture_with("agents:\n  - {name: a, plugin: pi, mv: Q, period: often}\n"), schema),
      Contains("arch.yaml:5:34: agents[0].period: expected a duration, or 'sample' or 'operator'"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(architecture_with("agents:\n  - {name: a, mv: Q}\n"), schema),
                      Contains("arch.yaml:5:5: agents[0]: missing required key 'plugin'"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(architecture_with("llm_backends:\n  x: {url: here}\n"), schema),
                      Contains("arch.yaml:5:3: llm_backends.x: missing required key 'plugin'"));
  REQUIRE_THROWS_WITH(arcmas::validate_against(architecture_with("orchestrator: {plugin: chain}\n"), schema),
                      Contains("arch.yaml:1:1: (document): keys 'orchestrator', 'controller' cannot be used together"));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(arcmas::load_yaml_text("architecture: none\nagents: []\n", "arch.yaml"), schema),
      Contains("arch.yaml:1:1: (document): missing required key 'orchestrator' or 'controller'"));
  REQUIRE_THROWS_WITH(
      arcmas::validate_against(arcmas::load_yaml_text("controller: {plugin: pi}\n", "arch.yaml"), schema),
      Contains("arch.yaml:1:1: (document): missing required key 'architecture'"));
}

TEST_CASE("the run schema wants both halves", "[document][schemas]") {
  const json run = schema_file("run.schema.json");
  REQUIRE_THROWS_WITH(arcmas::validate_against(scenario_with(""), run),
                      Contains("scn.yaml:1:1: (document): missing required key 'architecture'"));
  Document merged = scenario_with("");
  arcmas::merge_into(merged, architecture_with(""));
  arcmas::apply_override(merged, "solver.rtoll=1");
  REQUIRE_THROWS_WITH(arcmas::validate_against(merged, run),
                      Contains("--set solver.rtoll=1: solver.rtoll: unknown key 'rtoll'"));
}

TEST_CASE("a document of more than 250 000 values is refused before its tree is built, where it passes the bound",
          "[document]") {
  // A flow list of 300 000 items, 2 bytes each. The root, a's 1 and the
  // list are values too, so value 250 001 is item 249 997 (from 0), at
  // column 5 + 2 * 249 997.
  std::string list = "a: 1\nx: [";
  for (int i = 0; i < 300'000; ++i) list += i ? ",1" : "1";
  list += "]\n";
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text(list, "big.yaml"),
                      "big.yaml:2:" + std::to_string(5 + 2 * 249'997) +
                          ": the document holds more than 250000 values by here; expected a smaller document (a "
                          "scenario holds a few hundred values)");
  // Keys are not values: a map of 130 000 keys gives 260 000 nodes but
  // 130 002 values, which the converter accepts.
  std::string map = "m: {";
  for (int i = 0; i < 130'000; ++i) map += (i ? ", k" : "k") + std::to_string(i) + ": 1";
  map += "}\n";
  CHECK(arcmas::load_yaml_text(map, "keys.yaml").json.at("m").size() == 130'000);
  // Scalar text is bounded the same way: the key and 16 values of 1 MiB
  // are one byte over, at the 16th (line 17).
  std::string text = "l:\n";
  for (int i = 0; i < 17; ++i) text += "  - " + std::string(1 << 20, 'x') + "\n";
  REQUIRE_THROWS_WITH(arcmas::load_yaml_text(text, "text.yaml"),
                      Catch::StartsWith("text.yaml:17:5: the document holds more than 16 MiB of text by here"));
}
