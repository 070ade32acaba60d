// JSON pointers are built and split with nlohmann::json_pointer; names that
// hold "/" or "~" survive the round trip into messages.
#include <catch2/catch.hpp>

#include "arcmas/schema_defaults.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/run_config.hpp"
#include "run/experiment.hpp"

using nlohmann::json;

TEST_CASE("child_pointer escapes the new segment only", "[pointer]") {
  CHECK(arcmas::child_pointer("", "a") == "/a");
  CHECK(arcmas::child_pointer("/metrics", "a/b") == "/metrics/a~1b");
  CHECK(arcmas::child_pointer("/metrics", "x~y") == "/metrics/x~0y");
  CHECK(arcmas::child_pointer("/agents", "3") == "/agents/3");
  CHECK(arcmas::child_pointer("/a", "") == "/a/");
  CHECK(arcmas::escape_pointer_segment("a/b~c") == "a~1b~0c");
}

TEST_CASE("pointer_segments unescapes, and splits malformed pointers as written", "[pointer]") {
  using V = std::vector<std::string>;
  CHECK(arcmas::pointer_segments("").empty());
  CHECK(arcmas::pointer_segments("/") == V{""});
  CHECK(arcmas::pointer_segments("/agents/0/params") == V{"agents", "0", "params"});
  CHECK(arcmas::pointer_segments("/a~1b/c~0d/~01") == V{"a/b", "c~d", "~1"});
  CHECK(arcmas::pointer_segments("/disturbances/a~b") == V{"disturbances", "a~b"});
  CHECK(arcmas::pointer_segments("agents/3") == V{"agents", "3"});
  CHECK(arcmas::pointer_to_key("/disturbances/a~b") == "disturbances.a~b");
  CHECK(arcmas::pointer_to_key("agents/3") == "agents[3]");
}

TEST_CASE("a key holding '/' is read and located through its escaped pointer", "[pointer][run_config]") {
  arcmas::Document doc = arcmas::load_yaml_text(
      "duration: 60\n"
      "sample_period: 2\n"
      "controller: {plugin: c}\n"
      "noise:\n"
      "  a/b: {sigma: -1}\n",
      "p.yaml");
  arcmas::sdk::fill_defaults(doc.json, arcmas::load_schema_file(arcmas::schema_dir() / "run.schema.json"));
  REQUIRE_THROWS_WITH(arcmas::read_run_config(doc), "p.yaml:5:9: noise.a/b.sigma: must not be negative");
}
