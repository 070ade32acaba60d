// The pool and budget tests' shared campaign, for any HTTP backend: the
// loopback test server (a stand-in, not a model) answering as a faithful
// model would, a 4-run llm_mas_b campaign whose operator backend is given
// as YAML, and a sweep during which one endpoint of a pool is stopped.
#pragma once

#include <sys/wait.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include <fmt/format.h>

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

}  // namespace arcmas::test
