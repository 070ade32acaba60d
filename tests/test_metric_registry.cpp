// The registry of metric kinds is the one list of them: the schemas' enum
// of kinds and the docs' page docs/reference/metric-kinds.md are written
// from it (tools/docs/gen_reference.py, whose --check is a test of its own)
// and held to it here too, as is the refusal of a key a kind does not read.
// ARCMAS_UPDATE_DOCS=1 rewrites the page instead of comparing it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/errors.hpp"
#include "sim/metrics.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
using Catch::Matchers::Contains;

namespace {

std::vector<std::string> registry_names() {
  std::vector<std::string> names;
  for (const auto& k : arcmas::metric_kinds()) names.push_back(k.name);
  return names;
}

nlohmann::json metric_schema(const std::string& file) {
  return nlohmann::json::parse(read_file(source_dir() / "schemas" / file)).at("definitions").at("metric");
}

arcmas::MetricConfig config(const std::string& kind, std::vector<std::string> written) {
  arcmas::MetricConfig c;
  c.name = "m";
  c.kind = kind;
  c.signal = "x";
  c.pointer = "/metrics/m";
  c.given = written;
  c.written = std::move(written);
  return c;
}

// One signal column (index 1; 0 is t) and one MV.
arcmas::MetricResolver resolver() {
  arcmas::MetricResolver r;
  r.signal = [](const std::string& s, bool, const std::string& at) -> std::size_t {
    if (s != "x") throw arcmas::KeyError(at, "unknown signal '" + s + "'");
    return 1;
  };
  r.mv = [](const std::string&, const std::string&) { return 0; };
  r.agent = [](const std::string&) { return std::size_t{0}; };
  r.element = [](const std::string&) { return -1; };
  return r;
}

}  // namespace

TEST_CASE("metric registry: the schemas' enum of kinds is the registry's names, in its order") {
  const auto names = registry_names();
  REQUIRE(names.size() == 16);
  for (const char* file : {"scenario.schema.json", "run.schema.json"}) {
    INFO(file);
    CHECK(metric_schema(file).at("properties").at("kind").at("enum").get<std::vector<std::string>>() == names);
  }
}

TEST_CASE("metric registry: every key a kind reads is a key of the schema's metric, sorted, required among them") {
  const auto props = metric_schema("scenario.schema.json").at("properties");
  std::set<std::string> seen;
  for (const auto& k : arcmas::metric_kinds()) {
    INFO(k.name);
    CHECK(std::is_sorted(k.keys.begin(), k.keys.end()));
    CHECK(!k.description.empty());
    CHECK(k.description.find('\n') == std::string::npos);
    CHECK(k.make != nullptr);
    CHECK(seen.insert(k.name).second);
    for (const auto& key : k.keys) CHECK(props.contains(key));
    for (const auto& key : k.required) CHECK(std::find(k.keys.begin(), k.keys.end(), key) != k.keys.end());
  }
}

TEST_CASE("metric registry: docs/reference/metric-kinds.md is what arcmas describe --metric-kinds prints") {
  const auto page = source_dir() / "docs" / "reference" / "metric-kinds.md";
  const std::string expected = arcmas::metric_kinds_markdown();
  if (const char* update = std::getenv("ARCMAS_UPDATE_DOCS"); update && std::string(update) == "1")
    write_file(page, expected);
  CHECK(read_file(page) == expected);
  const auto r = run_cli("describe --metric-kinds");
  REQUIRE(r.exit_code == 0);
  CHECK(r.output == expected);
  // One row per kind, each naming it.
  for (const auto& name : registry_names()) CHECK_THAT(expected, Contains("| `" + name + "` |"));
}

TEST_CASE("metric registry: a key the kind does not read is refused at the key, listing what it takes") {
  const std::vector<arcmas::MetricConfig> bad{config("max", {"signal", "threshold"})};
  try {
    arcmas::MetricSet set(bad, resolver(), 1);
    FAIL("accepted a threshold on a max metric");
  } catch (const arcmas::KeyError& e) {
    CHECK(e.pointer() == "/metrics/m/threshold");
    CHECK(std::string(e.what()) == "a 'max' metric takes no 'threshold'; it takes on, signal");
  }
  // A key present but not written (a schema's default) is no mistake.
  auto defaulted = config("max", {"signal"});
  defaulted.given.push_back("threshold");
  CHECK_NOTHROW(arcmas::MetricSet({defaulted}, resolver(), 1));
  // A window on a kind that covers the whole run, with the kinds that take one.
  try {
    arcmas::MetricSet set({config("min", {"from", "signal"})}, resolver(), 1);
    FAIL("accepted a window on a min metric");
  } catch (const arcmas::KeyError& e) {
    CHECK(e.pointer() == "/metrics/m/from");
    CHECK(std::string(e.what()) ==
          "a 'min' metric covers the whole run; only overshoot and settling_time take 'from' and 'to'");
  }
  CHECK_THROWS_WITH(arcmas::MetricSet({config("mean", {})}, resolver(), 1), "unknown metric kind 'mean'");
}

TEST_CASE("metric registry: each kind's factory builds the metric its line describes") {
  auto above = config("time_above", {"signal", "threshold"});
  above.threshold = 1.0;
  above.name = "above";
  auto peak = config("max", {"signal"});
  peak.name = "peak";
  auto iae = config("iae", {"signal", "ref"});
  iae.ref = 1.0;
  iae.name = "iae";
  arcmas::MetricSet set({above, peak, iae}, resolver(), 1);
  const std::int32_t none[1] = {-1};
  // x = 0, 2, 3 on a 1 s grid: 2 s above 1, peak 3, Σ|x - 1| = 1 + 1 + 2.
  for (int k = 0; k < 3; ++k) {
    const double row[2] = {double(k), k == 0 ? 0.0 : double(k + 1)};
    set.sample(arcmas::SampleView{k * 1'000'000LL, 1.0, row, none, none, none, nullptr});
  }
  const auto v = set.values();
  CHECK(v.at("above").get<double>() == Approx(2.0 / 3600));
  CHECK(v.at("peak").get<double>() == 3.0);
  CHECK(v.at("iae").get<double>() == Approx(4.0));
}

TEST_CASE("metric registry: switches count every change of winner, effective_switches only those off a bound") {
  // One MV; elements 0 (a guard) and 1 (a loop). The winner goes 1, 0, 1,
  // 0, 1; the samples where the guard wins sit on the MV's bound (the
  // guard's request equals it), so the element holding the MV off its
  // bounds is the loop throughout. Then the guard wins off the bound: one
  // effective change, and one back.
  auto raw = config("switches", {});
  raw.name = "raw";
  auto effective = config("effective_switches", {});
  effective.name = "effective";
  arcmas::MetricSet set({raw, effective}, resolver(), 1);
  const double row[2] = {0.0, 0.0};
  const std::int32_t none[1] = {-1};
  const std::vector<std::pair<std::int32_t, char>> samples{{1, 0}, {0, 1}, {1, 0}, {0, 1}, {1, 0}, {0, 0}, {1, 0}};
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const std::int32_t winner[1] = {samples[k].first};
    const char at_bound[1] = {samples[k].second};
    set.sample(arcmas::SampleView{static_cast<long long>(k) * 1'000'000LL, 1.0, row, winner, none, none, at_bound});
  }
  const auto v = set.values();
  CHECK(v.at("raw").get<double>() == 6.0);
  CHECK(v.at("effective").get<double>() == 2.0);
}
