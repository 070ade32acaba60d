// The codec registry (codec/codec.hpp) is the one list of output formats:
// the schemas' `compression` enums and the level bounds of
// `compression_level` agree with it, and each codec's name, suffix and
// stream round-trip as the rest of the engine reads them.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "codec/codec.hpp"
#include "test_support.hpp"

namespace {

// Every object under @p j that has the member @p key, depth first.
void find_members(const nlohmann::json& j, const std::string& key, std::vector<nlohmann::json>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      if (k == key) out.push_back(v);
      find_members(v, key, out);
    }
  } else if (j.is_array()) {
    for (const auto& v : j) find_members(v, key, out);
  }
}

nlohmann::json schema(const std::string& name) {
  std::ifstream in(arcmas::test::source_dir() / "schemas" / name);
  REQUIRE(in);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST_CASE("every schema's compression enum lists the registry's codecs, in its order") {
  std::vector<std::string> names;
  for (const arcmas::Codec* c : arcmas::codecs()) names.push_back(c->name());
  REQUIRE(names.size() >= 3);
  int max_level = 0;
  for (const arcmas::Codec* c : arcmas::codecs()) max_level = std::max(max_level, c->max_level());
  for (const char* file : {"scenario.schema.json", "run.schema.json", "campaign.schema.json"}) {
    INFO(file);
    std::vector<nlohmann::json> found;
    find_members(schema(file), "compression", found);
    std::size_t enums = 0;
    for (const auto& j : found)
      if (j.is_object() && j.contains("enum")) {
        CHECK(j.at("enum").get<std::vector<std::string>>() == names);
        ++enums;
      }
    CHECK(enums >= 1);
    std::vector<nlohmann::json> levels;
    find_members(schema(file), "compression_level", levels);
    for (const auto& j : levels)
      if (j.is_object() && j.contains("maximum")) CHECK(j.at("maximum").get<int>() == max_level);
  }
}

TEST_CASE("each codec's name, suffix and stream round-trip through the engine's functions") {
  for (const arcmas::Codec* c : arcmas::codecs()) {
    DYNAMIC_SECTION(c->name()) {
      CHECK(&arcmas::codec_of(c->id()) == c);
      CHECK(arcmas::parse_compression(c->name()) == c->id());
      CHECK(std::string(arcmas::compression_suffix(c->id())) == c->suffix());
      CHECK(arcmas::compression_of(std::string("trajectory.csv") + c->suffix()) == c->id());
      const std::string text = "t,x\n0,1\n2,3\n";
      for (int level : {c->min_level(), c->max_level()}) {
        const auto d = arcmas::decode_text(arcmas::compress_text(text, c->id(), level == 0 ? 0 : level), c->id());
        CHECK(d.text == text);
        CHECK(d.damage.empty());
      }
    }
  }
}
