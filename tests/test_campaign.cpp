// The campaign file and its plan: located schema and semantic errors, the
// derived seeds (known values, the same on every machine), grid and zip
// expansion, exclusion, stable run ids, and --shard slices that are
// disjoint and cover the plan.
#include <catch2/catch.hpp>

#include <set>

#include "base/errors.hpp"
#include "campaign/campaign.hpp"
#include "test_support.hpp"

using namespace arcmas;
using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

// A campaign file beside two stand-in input files (the loader hashes them;
// it does not read them as scenarios).
struct CampaignDir {
  TempDir tmp{"campaign"};
  CampaignDir() {
    write_file(tmp.path() / "s.yaml", "scenario: s\n");
    write_file(tmp.path() / "a.yaml", "architecture: a\n");
    write_file(tmp.path() / "b.yaml", "architecture: b\n");
  }
  fs::path write(const std::string& text) const {
    const fs::path p = tmp.path() / "c.yaml";
    write_file(p, text);
    return p;
  }
};

std::string error_of(const fs::path& p) {
  try {
    load_campaign(p);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("campaign: derived seeds are SplitMix64 from the campaign seed, known values") {
  // SplitMix64 from state 0 gives 0xe220a8397b1dcdaf first; shifted right by one.
  CHECK(derived_seed(0, 0) == 0xe220a8397b1dcdafULL >> 1);
  CHECK(derived_seed(0, 0) == 8147104208329303767ULL);
  CHECK(derived_seed(0, 1) == 3980143261097177850ULL);
  CHECK(derived_seed(0, 2) == 243808509735772839ULL);
  CHECK(derived_seed(2024, 0) == 5743998236218586730ULL);
  CHECK(derived_seed(2024, 1) == 896806065835407721ULL);
  CHECK(derived_seed(12345, 999) == 5573186182202589574ULL);
  for (std::uint64_t i = 0; i < 1000; ++i) CHECK(derived_seed(7, i) <= 0x7fffffffffffffffULL);
}

TEST_CASE("campaign: the plan is scenario x architecture x grid x seeds, zip groups walk together") {
  CampaignDir d;
  const auto p = d.write(
      "name: t\nscenarios: [s.yaml]\narchitectures: [a.yaml, b.yaml]\nseeds: {count: 2, campaign_seed: 5}\n"
      "set: [duration=600]\n"
      "grid:\n  x: [p.x=1, p.x=2]\n  y: [p.y=1, p.y=2, p.y=3]\n  z: [p.z=a, p.z=b, p.z=c]\nzip: [[y, z]]\n");
  const Campaign c = load_campaign(p);
  // 2 architectures x (2 x points of the zipped pair: 3) x 2 seeds.
  REQUIRE(c.runs.size() == 2 * 2 * 3 * 2);
  CHECK(c.seeds == std::vector<std::uint64_t>{derived_seed(5, 0), derived_seed(5, 1)});
  const PlannedRun& r0 = c.runs[0];
  CHECK(r0.architecture == "a.yaml");
  CHECK(r0.grid == std::map<std::string, std::string>{{"x", "1"}, {"y", "1"}, {"z", "a"}});
  CHECK(r0.overrides == std::vector<std::string>{"duration=600", "p.x=1", "p.y=1", "p.z=a"});
  CHECK(r0.seed == derived_seed(5, 0));
  CHECK(c.runs[1].seed == derived_seed(5, 1));
  CHECK(c.runs[1].grid == r0.grid);
  // Seeds fastest, then the last dimension (the zipped y, z), then x.
  CHECK(c.runs[2].grid == std::map<std::string, std::string>{{"x", "1"}, {"y", "2"}, {"z", "b"}});
  CHECK(c.runs[4].grid == std::map<std::string, std::string>{{"x", "1"}, {"y", "3"}, {"z", "c"}});
  CHECK(c.runs[6].grid == std::map<std::string, std::string>{{"x", "2"}, {"y", "1"}, {"z", "a"}});
  CHECK(c.runs[12].architecture == "b.yaml");
  std::set<std::string> ids;
  std::set<std::size_t> points;
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    CHECK(c.runs[i].index == i);
    CHECK(c.runs[i].id.size() == 12);
    ids.insert(c.runs[i].id);
    points.insert(c.runs[i].point);
  }
  CHECK(ids.size() == c.runs.size());
  CHECK(points.size() == 12);  // (architecture, grid point) combinations

  // The same file gives the same ids; an input file's content is part of them.
  CHECK(load_campaign(p).runs[5].id == c.runs[5].id);
  write_file(d.tmp.path() / "b.yaml", "architecture: b2\n");
  const Campaign c2 = load_campaign(p);
  CHECK(c2.runs[0].id == c.runs[0].id);
  CHECK(c2.runs[12].id != c.runs[12].id);
}

TEST_CASE("campaign: a point of several overrides, listed seeds, exclude") {
  CampaignDir d;
  const auto p = d.write(
      "name: t\nscenarios: [s.yaml]\narchitectures: [a.yaml, b.yaml]\nseeds: [3, 1]\n"
      "grid:\n  rate: [[a.0.r=5, a.1.r=5], [a.0.r=5, a.1.r=7]]\n"
      "exclude:\n  - {architecture: b, rate: '5'}\n  - {seed: 1, architecture: a.yaml}\n");
  const Campaign c = load_campaign(p);
  CHECK(c.axes.at(0).points.at(0).label == "5");
  CHECK(c.axes.at(0).points.at(1).label == "a.0.r=5; a.1.r=7");
  // a: 2 points x seed 3 only; b: the second point x 2 seeds.
  REQUIRE(c.runs.size() == 4);
  CHECK(c.runs[0].seed == 3);
  CHECK(c.runs[1].architecture == "a.yaml");
  CHECK(c.runs[1].seed == 3);
  CHECK(c.runs[2].architecture == "b.yaml");
  CHECK(c.runs[2].grid.at("rate") == "a.0.r=5; a.1.r=7");
  CHECK(c.runs[3].seed == 1);
}

TEST_CASE("campaign: bad campaign files end with one located line") {
  CampaignDir d;
  const std::string head = "name: t\nscenarios: [s.yaml]\narchitectures: [a.yaml]\n";
  const std::string c = (d.tmp.path() / "c.yaml").string();
  struct Case {
    std::string text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {head + "seeds: [1]\nsedes: 3\n", c + ":5:1: sedes: unknown key 'sedes'"},
      {"name: t\nscenarios: [s.yaml]\nseeds: [1]\n", c + ":1:1: (document): missing required key 'architectures'"},
      {head + "seeds: {count: 0, campaign_seed: 1}\n", c + ":4:"},
      {head + "seeds: [1, 2, 1]\n", c + ":4:15: seeds[2]: seed 1 is listed twice"},
      {"name: t\nscenarios: [s.yaml, nope.yaml]\narchitectures: [a.yaml]\nseeds: [1]\n",
       c + ":2:21: scenarios[1]: no such file: "},
      {head + "seeds: [1]\ngrid:\n  x: [p=1, p=2]\n  y: [q=1]\nzip: [[x, y]]\n",
       c + ":8:11: zip[0][1]: axis 'y' has 1 points and 'x' has 2; zipped axes need as many"},
      {head + "seeds: [1]\ngrid:\n  x: [p=1]\nzip: [[x, w]]\n", c + ":7:11: zip[0][1]: 'w' is not a grid axis"},
      {head + "seeds: [1]\ngrid:\n  x: [p1]\n", c + ":6:7: grid.x[0]: expected a key=value override"},
      {head + "seeds: [1]\nexclude: [{colour: red}]\n",
       c + ":5:12: exclude[0].colour: 'colour' is neither scenario, architecture, seed nor a grid axis"},
      {head + "seeds: [1]\nexclude: [{seed: 9}]\n", c + ":5:12: exclude[0].seed: no run has seed '9'"},
      {head + "seeds: [1]\nexclude: [{seed: 1}]\n", c + ":5:1: exclude: every run is excluded; the plan is empty"},
      {head + "seeds: [1]\nname: u\n", c + ":5:1: "},
  };
  for (const auto& k : cases) {
    const std::string e = error_of(d.write(k.text));
    INFO(k.text);
    CHECK_THAT(e, Catch::StartsWith(k.expected));
    CHECK(e.find('\n') == std::string::npos);
  }
}

TEST_CASE("campaign: --shard slices are disjoint and cover the plan") {
  std::vector<PlannedRun> runs(23);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    runs[i].index = i;
    runs[i].id = std::to_string(i);
  }
  for (std::size_t n : {1u, 2u, 5u, 23u, 40u}) {
    std::multiset<std::string> seen;
    for (std::size_t k = 1; k <= n; ++k)
      for (const auto& r : shard(runs, k, n)) seen.insert(r.id);
    CHECK(seen.size() == runs.size());
    for (const auto& r : runs) CHECK(seen.count(r.id) == 1);
  }
  CHECK(shard(runs, 2, 5).front().index == 1);
  CHECK(shard(runs, 2, 5).size() == 5);
  CHECK(parse_shard("3/4") == std::pair<std::size_t, std::size_t>{3, 4});
  for (const char* bad : {"0/4", "5/4", "4", "a/4", "1/0", "-1/3", ""})
    CHECK_THROWS_AS(parse_shard(bad), ConfigError);
}
