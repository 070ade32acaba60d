// The pool and budget tests' shared campaign, for any HTTP backend: the
// loopback test server (a stand-in, not a model) answering as a faithful
// model would, a 4-run llm_mas_b campaign whose operator backend is given
// as YAML, and a sweep during which one endpoint of a pool is stopped.
#pragma once

#include <sys/wait.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include <fmt/format.h>

#include <catch2/catch.hpp>

#include "llm_answers.hpp"
#include "llm_test_server.hpp"
#include "test_support.hpp"

namespace arcmas::test {

/** @p s answers as a faithful model would, each answer after @p latency. */
inline void serve_faithfully(LlmTestServer& s, std::chrono::milliseconds latency = std::chrono::milliseconds(25)) {
  s.set_default(LlmBehaviour::computed(faithful_answer));
  s.set_latency(latency);
}

/** DIR/NAME.yaml: llm_mas_b on a 600 s Case IIB, seeds 1-4 (60 calls a run),
 *  its operator backend @p backend_yaml (a YAML flow mapping). */
inline std::filesystem::path write_pool_campaign(const std::filesystem::path& dir, const std::string& name,
                                                 const std::string& backend_yaml) {
  const std::filesystem::path p = dir / (name + ".yaml");
  write_file(p, fmt::format("name: {}\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2, 3, 4]\n"
                            "set: [\"duration=600\", \"llm_backends.operator={}\"]\n",
                            name, scenario("case_iib").string(), scenario("llm_mas_b").string(), backend_yaml));
  return p;
}

/** `arcmas sweep CAMPAIGN --out OUT -j 2 EXTRA`, its output and exit code. */
inline CommandResult sweep_two_jobs(const std::filesystem::path& campaign, const std::filesystem::path& out,
                                    const std::string& extra = "") {
  return run_cli(fmt::format("sweep {} --out {} -j 2 {} 2>&1", campaign.string(), out.string(), extra));
}

/** How a sweep ended whose pool lost an endpoint on the way. */
struct StoppedMidSweep {
  bool exited{false};       // the sweep exited (was not killed)
  int exit_code{-1};        // its exit code, when it exited
  std::size_t answered{0};  // requests the stopped server had answered when it went
  std::string log;          // the sweep's output
};

/** Run `arcmas sweep CAMPAIGN --out OUT -j 2` (output to @p log), stop
 *  @p stopped once it and @p survivor have answered @p after requests
 *  between them (or after 60 s), and wait for the sweep to end. */
inline StoppedMidSweep sweep_stopping_one(const std::filesystem::path& campaign, const std::filesystem::path& out,
                                          std::optional<LlmTestServer>& stopped, const LlmTestServer& survivor,
                                          std::size_t after, const std::filesystem::path& log) {
  const int pid = spawn_process(cli_path().string(), {"sweep", campaign.string(), "--out", out.string(), "-j", "2"},
                                log);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (stopped->request_count() + survivor.request_count() < after && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  StoppedMidSweep r;
  r.answered = stopped->request_count();
  stopped.reset();
  int status = 0;
  if (waitpid(pid, &status, 0) == pid && WIFEXITED(status)) {
    r.exited = true;
    r.exit_code = WEXITSTATUS(status);
  }
  r.log = read_file(log);
  return r;
}

/** What the stopped-endpoint sweep of a pool test left behind. */
struct LostEndpointSweep {
  std::string stopped_url;  // the endpoint that went
  std::size_t answered{0};  // requests it had answered when it went
};

/** A pool test's stopped-endpoint sweep, for a backend whose YAML
 *  @p backend makes from its endpoints' YAML: the campaign against one
 *  faithful server (DIR/reference), then against a pool of two (DIR/pool),
 *  one of which is stopped once the pool has answered a quarter of the
 *  calls. Checks that the sweep ends on its own with exit 0 and that the
 *  other endpoint took the rest. */
inline LostEndpointSweep sweep_losing_an_endpoint(const std::filesystem::path& dir, const std::string& name,
                                                  const std::function<std::string(const std::string&)>& backend) {
  LlmTestServer reference, survivor;
  std::optional<LlmTestServer> stopped;
  stopped.emplace();
  for (auto* s : {&reference, &survivor, &*stopped}) serve_faithfully(*s);
  LostEndpointSweep lost;
  lost.stopped_url = stopped->base_url();

  const auto one = write_pool_campaign(dir / "0", name, backend("base_url: '" + reference.base_url() + "'"));
  REQUIRE(sweep_two_jobs(one, dir / "reference").exit_code == 0);

  const auto pool = write_pool_campaign(
      dir / "1", name, backend(fmt::format("base_url: ['{}', '{}']", lost.stopped_url, survivor.base_url())));
  const StoppedMidSweep stop = sweep_stopping_one(pool, dir / "pool", stopped, survivor, 60, dir / "sweep.log");
  lost.answered = stop.answered;
  INFO(stop.log);
  REQUIRE(stop.exited);
  CHECK(stop.exit_code == 0);
  CHECK(lost.answered > 0);
  CHECK(survivor.request_count() > 120);
  return lost;
}

/** Checks that each run of DIR/pool has the metrics of its run in
 *  DIR/reference (60 LLM calls each) but for llm_calls, the requests sent,
 *  which may be more; returns how many more in all. */
inline double check_pool_metrics_but_resent(const std::filesystem::path& dir) {
  const auto ids_ref = plan_run_ids(dir / "reference"), ids_pool = plan_run_ids(dir / "pool");
  REQUIRE(ids_ref.size() == 4);
  REQUIRE(ids_pool.size() == 4);
  double resent = 0;
  for (std::size_t i = 0; i < ids_ref.size(); ++i) {
    auto a = read_metrics(dir / "reference" / "runs" / ids_ref[i]);
    auto b = read_metrics(dir / "pool" / "runs" / ids_pool[i]);
    CHECK(a.at("llm_calls") == 60);
    CHECK(b.at("llm_calls") >= 60);
    resent += b.at("llm_calls") - 60;
    a.erase("llm_calls");
    b.erase("llm_calls");
    CHECK(a == b);
  }
  return resent;
}

}  // namespace arcmas::test
