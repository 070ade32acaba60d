// The per-sample path allocates nothing: after the first recorded sample, a
// whole run with every output on makes no heap allocation on the thread
// that runs it. Every operator new of this test program is counted per
// thread; a recorder in front of the real run directory reads the count
// at every trajectory row.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include "config/run_config.hpp"
#include "output/run_directory.hpp"
#include "plugin/plugin_loader.hpp"
#include "run/experiment.hpp"
#include "sim/simulation.hpp"
#include "test_support.hpp"

namespace {
thread_local long allocations = 0;
}  // namespace

void* operator new(std::size_t n) {
  ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

using arcmas::Recorder;

// Forwards every record to the run directory; at each trajectory row,
// notes how many allocations this thread has made so far.
class CountingRecorder final : public Recorder {
 public:
  CountingRecorder(Recorder& inner, std::size_t rows) : inner_(inner) { counts_.reserve(rows + 1); }
  void begin_trajectory(const std::vector<std::string>& c, std::size_t n, const std::vector<std::string>& e) override {
    inner_.begin_trajectory(c, n, e);
  }
  void trajectory_row(const double* values, const int32_t* winners) override {
    inner_.trajectory_row(values, winners);
    if (counts_.size() < counts_.capacity()) counts_.push_back(allocations);
  }
  void agent_record(std::size_t i, std::string_view line) override { inner_.agent_record(i, line); }
  void begin_agents(const std::vector<std::string>& names) override { inner_.begin_agents(names); }
  void orchestrator_record(std::string_view line) override { inner_.orchestrator_record(line); }
  void begin_supervisor() override { inner_.begin_supervisor(); }
  void supervisor_record(std::string_view line) override { inner_.supervisor_record(line); }
  void begin_controller() override { inner_.begin_controller(); }
  void controller_record(std::string_view line) override { inner_.controller_record(line); }
  void tick() override { inner_.tick(); }
  void flush() override { inner_.flush(); }

  const std::vector<long>& counts() const { return counts_; }

 private:
  Recorder& inner_;
  std::vector<long> counts_;
};

// Allocations of the running thread between the first and the last
// recorded row of a whole run of @p architecture on @p scenario.
long allocations_after_first_row(const std::string& scenario, const std::string& architecture,
                                 const std::vector<std::string>& overrides, std::size_t rows) {
  arcmas::test::TempDir tmp("per-sample-alloc");
  arcmas::Document doc = arcmas::build_run_document(arcmas::test::scenario(scenario),
                                                    arcmas::test::scenario(architecture), overrides, {});
  arcmas::RunConfig config = arcmas::read_run_config(doc);
  arcmas::PluginLoader loader;
  arcmas::Simulation sim(doc, config, loader);
  sim.keep_command_history(true);  // as the bench runs it
  arcmas::RunDirectory dir(tmp.path() / "run", false, {{"status", "running"}, {"engine", {{"name", "arcmas"}}}});
  dir.set_outputs(config.outputs);
  CountingRecorder counting(dir, rows);
  const auto stats = sim.run(&counting);
  INFO(scenario << " + " << architecture << ": " << stats.samples << " samples");
  REQUIRE(counting.counts().size() == rows);
  return counting.counts().back() - counting.counts().front();
}

}  // namespace

TEST_CASE("Architecture A on Case IIB allocates nothing per sample, outputs on") {
  // 74 000 s at 2 s: 37 000 rows, the first at t = 0.
  CHECK(allocations_after_first_row("case_iib", "arc", {}, 37000) == 0);
}

TEST_CASE("Every solver method allocates nothing per sample") {
  for (const char* method : {"rk4", "arkode_erk_fixed", "arkode_erk", "cvode_bdf"}) {
    INFO("solver " << method);
    CHECK(allocations_after_first_row("case_iib", "arc", {std::string("solver.method=") + method, "duration=2 h"},
                                      3600) == 0);
  }
}

TEST_CASE("Compressed outputs allocate nothing per sample either") {
  // The compressors' state is made once (zlib and zstd take it from
  // malloc, at the writer's first member) and reused for every member.
  for (const char* codec : {"gzip", "zstd"}) {
    INFO("compression " << codec);
    CHECK(allocations_after_first_row("case_iib", "arc", {std::string("outputs.compression=") + codec, "duration=2 h"},
                                      3600) == 0);
  }
}
