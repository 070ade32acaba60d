// The run budget (run/run_budget.hpp): its counts are exact where the
// periods say them (samples, LLM calls), its bytes within a factor of two
// of what a real run writes at every outputs level, codec and cassette
// format, and a figure past a limit is one located line naming the key
// that drives it.
#include <catch2/catch.hpp>

#include <filesystem>

#include "base/errors.hpp"
#include "config/run_config.hpp"
#include "plugin/plugin_loader.hpp"
#include "run/experiment.hpp"
#include "run/run_budget.hpp"
#include "sim/simulation.hpp"
#include "test_support.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

struct Measured {
  arcmas::Budget estimate;
  double written{0};  // bytes of every file of the run directory
  double calls{0};    // the run's llm_calls metric
  long samples{0};
};

double bytes_under(const std::filesystem::path& dir) {
  double total = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) total += static_cast<double>(e.file_size());
  return total;
}

// The estimate of SCENARIO + ARCH with @p overrides, and what the run wrote.
Measured measure(const std::string& scenario, const std::string& arch, const std::vector<std::string>& overrides,
                 const std::string& plant = "cowbarn") {
  arcmas::test::TempDir tmp("run-budget");
  Measured m;
  {
    arcmas::Document doc = arcmas::build_run_document(arcmas::test::scenario(scenario, plant),
                                                      arcmas::test::scenario(arch, plant), overrides, {});
    const arcmas::RunConfig config = arcmas::read_run_config(doc);
    arcmas::PluginLoader loader;
    arcmas::Simulation sim(doc, config, loader);
    m.estimate = arcmas::RunBudget(doc, sim.assembly()).estimate();
  }
  arcmas::RunRequest req;
  req.scenario = arcmas::test::scenario(scenario, plant);
  req.architecture = arcmas::test::scenario(arch, plant);
  req.overrides = overrides;
  req.out = tmp.path() / "run";
  const arcmas::RunOutcome r = arcmas::run_experiment(req);
  INFO(r.error);
  REQUIRE(r.status == arcmas::RunStatus::complete);
  m.written = bytes_under(tmp.path() / "run");
  m.calls = r.metrics.value("llm_calls", 0.0);
  return m;
}

}  // namespace

TEST_CASE("The estimate counts samples and LLM calls as the periods say") {
  // Case IIB cut to 1 h: 1800 samples at 2 s; C's six LLM agents poll every
  // 60 s (60 polls each) and its LLM supervisor ticks every 600 s (6).
  const Measured c = measure("case_iib", "llm_mas_c", {"duration=3600"});
  CHECK(c.estimate.samples == 1800);
  CHECK(c.estimate.llm_calls == 6 * 60 + 6);
  CHECK(c.calls == c.estimate.llm_calls);
  // The monolith steps every sample but asks its LLM every llm_period (60 s).
  const Measured d = measure("case_iib", "monolith_d", {"duration=3600"});
  CHECK(d.estimate.llm_calls == 60);
  CHECK(d.calls == 60);
  // A warmup is sampled and polled too.
  const Measured warm = measure("case_iib", "llm_mas_b", {"duration=3600", "warmup=600"});
  CHECK(warm.estimate.samples == 2100);
  CHECK(warm.estimate.llm_calls == 6 * 70);
  CHECK(warm.calls == warm.estimate.llm_calls);
  const Measured rule = measure("case_iib", "rule_mas", {"duration=3600"});
  CHECK(rule.estimate.llm_calls == 0);
}

TEST_CASE("The estimated bytes are within a factor of two of a real run's, at every level and codec") {
  struct Case {
    const char* scenario;
    const char* arch;
    const char* plant;
  };
  const Case cases[] = {{"case_iib", "llm_mas_c", "cowbarn"},
                        {"case_iib", "arc_mas", "cowbarn"},
                        {"case_iib", "monolith_d", "cowbarn"},
                        {"minphase", "minphase_llm", "quadtank"}};
  const std::vector<std::vector<std::string>> outputs = {
      {},
      {"outputs.compression=gzip"},
      {"outputs.compression=zstd"},
      {"outputs.level=decimated", "record_period=60"},
      {"outputs.level=decimated", "record_period=60", "outputs.compression=zstd"},
      {"outputs.level=metrics"},
      {"outputs.level=metrics", "outputs.compression=gzip"},
      {"outputs.cassette=deduplicated"},
      {"outputs.cassette=deduplicated", "outputs.compression=zstd"},
      {"outputs.significant_digits=6"}};
  for (const auto& c : cases)
    for (auto o : outputs) {
      o.push_back("duration=3600");
      const Measured m = measure(c.scenario, c.arch, o, c.plant);
      INFO(c.scenario << " + " << c.arch << " with " << o.front() << (o.size() > 2 ? " ..." : "") << ": estimate "
                      << m.estimate.bytes << " bytes, written " << m.written);
      CHECK(m.estimate.bytes <= 2 * m.written);
      CHECK(m.estimate.bytes >= m.written / 2);
    }
}

TEST_CASE("A figure past its limit is refused at the key that drives it") {
  auto refusal = [](const std::string& arch, const std::vector<std::string>& overrides) -> std::string {
    arcmas::Document doc = arcmas::build_run_document(arcmas::test::scenario("case_iib"),
                                                      arcmas::test::scenario(arch), overrides, {});
    const arcmas::RunConfig config = arcmas::read_run_config(doc);
    arcmas::PluginLoader loader;
    arcmas::Simulation sim(doc, config, loader);
    try {
      arcmas::RunBudget(doc, sim.assembly()).check(doc, config.limits.run);
    } catch (const arcmas::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(refusal("arc", {}).empty());
  CHECK(refusal("llm_mas_c", {}).empty());
  CHECK_THAT(refusal("arc", {"duration=1e12 s"}),
             StartsWith("--set duration=1e12 s: duration: this run would write about ") && Contains(" TB, ") &&
                 Contains(" TB of it 5e+11 lines of trajectory.csv (limit 5 GB per run)") &&
                 Contains("--set limits.run_bytes="));
  CHECK_THAT(refusal("arc", {"sample_period=0.000001 s"}),
             StartsWith("--set sample_period=0.000001 s: sample_period: this run would write about 14 TB"));
  CHECK_THAT(refusal("llm_mas_b", {"sample_period=1 ms", "operator_period=1 ms"}),
             StartsWith("--set operator_period=1 ms: operator_period: this run would write about") &&
                 Contains("of llm/calls.jsonl"));
  // Metrics only: nothing much written, but the samples and the calls are still held.
  CHECK_THAT(refusal("arc", {"duration=1e12 s", "outputs.level=metrics"}),
             StartsWith("--set duration=1e12 s: duration: this run would take 5e+11 samples (1e+12 s at a sample "
                        "period of 2 s; limit 1e+08 per run)"));
  CHECK_THAT(refusal("llm_mas_b", {"sample_period=1 ms", "operator_period=1 ms", "outputs.level=metrics",
                                   "outputs.cassette=none"}),
             StartsWith("--set operator_period=1 ms: operator_period: this run would make about 4.4e+08 LLM calls"));
  // Raised explicitly, each passes.
  CHECK(refusal("arc", {"duration=1e12 s", "limits.run_bytes=200TB", "limits.run_samples=1e12"}).empty());
  CHECK(refusal("arc", {"duration=1e12 s", "outputs.level=metrics", "limits.run_samples=1e12"}).empty());
  // Lowered, a shipped run is refused: the key is read.
  CHECK_THAT(refusal("llm_mas_c", {"limits.run_llm_calls=100"}),
             Contains("duration: this run would make about 7528 LLM calls (1234 calls of agent tc_5 every 60 s; "
                      "limit 100 per run)"));
}

TEST_CASE("A limit that is not a positive count or size is a located error") {
  auto error_of = [](const std::string& set) -> std::string {
    try {
      arcmas::Document doc = arcmas::build_run_document(arcmas::test::scenario("case_iib"),
                                                        arcmas::test::scenario("arc"), {set}, {});
      (void)arcmas::read_run_config(doc);
    } catch (const arcmas::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  CHECK(error_of("limits.run_bytes=20 GB").empty());
  CHECK(error_of("limits.run_bytes=512MiB").empty());
  CHECK(error_of("limits.run_bytes=2EB").empty());
  CHECK(error_of("limits.run_bytes=1.5e9").empty());
  CHECK(error_of("limits.run_bytes=170TB").empty());
  CHECK_THAT(error_of("limits.run_bytes=20 parsecs"),
             StartsWith("--set limits.run_bytes=20 parsecs: limits.run_bytes: expected a positive size"));
  CHECK_THAT(error_of("limits.run_samples=0"), StartsWith("--set limits.run_samples=0: limits.run_samples:"));
  CHECK_THAT(error_of("limits.run_sampels=10"), StartsWith("--set limits.run_sampels=10: limits.run_sampels:"));
}

TEST_CASE("Sizes and counts read as people write them") {
  CHECK(arcmas::bytes_text(58.8e6) == "59 MB");
  CHECK(arcmas::bytes_text(5e9) == "5 GB");
  CHECK(arcmas::bytes_text(2.34e12) == "2.3 TB");
  CHECK(arcmas::bytes_text(512) == "512 B");
  CHECK(arcmas::count_text(37000) == "37000");
  CHECK(arcmas::count_text(5e11) == "5e+11");
  CHECK(arcmas::limit_above(101e12) == 160e12);
  CHECK(arcmas::limit_above(7528) == 12000);
}
