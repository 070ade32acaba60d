// arcmas resume of llm_mas_b on Case IIB against the loopback test server
// (a stand-in for a model server): SIGKILLed at many moments, one of them
// while a poll's request is in flight; each resumed run equals the
// uninterrupted one, and the server's own log shows that no request whose
// answer was recorded is sent again, an in-flight one at most twice.
#include <catch2/catch.hpp>

#include <map>
#include <sys/wait.h>

#include <random>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "llm_answers.hpp"
#include "llm_test_server.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
using json = nlohmann::json;

namespace {

// Case IIB cut to 1 h (360 requests) to keep the test short.
std::vector<std::string> run_args(const std::filesystem::path& out, const std::string& base_url) {
  return {"run", scenario("case_iib").string(), scenario("llm_mas_b").string(), "--out", out.string(), "-q",
          "--set", "duration=1h", "--set",
          fmt::format("llm_backends.operator={{plugin: openai_compat, base_url: \"{}\", model: m, retries: 0}}",
                      base_url)};
}

/** What identifies a request: every message's role and text (the agent's
 *  identity and the state at its time). */
std::string user_message(const json& request) {
  std::string key;
  for (const auto& m : request.at("messages")) key += m.value("role", "") + ":" + m.value("content", "") + "\n";
  return key;
}

/** The user messages of the complete cassette lines of a run directory. */
std::set<std::string> recorded(const std::filesystem::path& dir) {
  std::set<std::string> out;
  if (!std::filesystem::exists(dir / "llm" / "calls.jsonl")) return out;
  std::istringstream in(drop_torn_tail(read_file(dir / "llm" / "calls.jsonl")));
  std::string line;
  while (std::getline(in, line)) out.insert(user_message(json::parse(line).at("request")));
  return out;
}

/** Outputs with the backend's measured latency (a wall time) taken out of
 *  the agents' records, the one field two live runs cannot share. */
std::map<std::string, std::string> comparable(const std::filesystem::path& dir) {
  return run_outputs_without_latencies(dir);
}

}  // namespace

TEST_CASE("llm_mas_b against the loopback server, SIGKILLed and resumed, equals the uninterrupted run", "[slow]") {
  LlmTestServer server;
  server.set_default(LlmBehaviour::computed(faithful_answer));
  server.set_latency(std::chrono::milliseconds(1));
  TempDir tmp("resume-llm");
  const auto ref = tmp.path() / "ref";
  {
    const int pid = spawn_cli(run_args(ref, server.base_url()));
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE(WIFEXITED(status));
    REQUIRE(WEXITSTATUS(status) == 0);
  }
  REQUIRE(server.request_count() == 360);
  const auto expected = comparable(ref);

  std::mt19937 rng(5);
  int resumed = 0, in_flight_checked = 0;
  for (int i = 0; i < 20; ++i) {
    const auto out = tmp.path() / fmt::format("k{}", i);
    const std::size_t sent_before = server.request_count();
    const int pid = spawn_cli(run_args(out, server.base_url()));
    bool killed = false;
    std::string in_flight;
    if (i == 0) {
      // During a poll: the 100th request is held by the server for 2 s; the
      // kill lands while the client waits for it.
      for (int k = 0; k < 99; ++k) server.push(LlmBehaviour::computed(faithful_answer));
      server.push(LlmBehaviour::sleep(std::chrono::milliseconds(2000), LlmBehaviour::computed(faithful_answer)));
      while (server.request_count() < sent_before + 100) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      in_flight = user_message(server.requests().at(sent_before + 99).json());
      killed = kill_after(pid, std::chrono::milliseconds(100));
    } else if (i == 1) {
      killed = kill_after(pid, std::chrono::milliseconds(20));  // in the first 100 ms
    } else {
      // At a random point of the run's progress: after the n-th request
      // reached the server, plus up to 3 ms.
      const std::size_t n = std::uniform_int_distribution<std::size_t>(1, 355)(rng);
      while (server.request_count() < sent_before + n) std::this_thread::sleep_for(std::chrono::microseconds(200));
      killed = kill_after(pid, std::chrono::microseconds(std::uniform_int_distribution<long>(0, 3000)(rng)));
    }
    INFO("kill " << i);
    if (!killed || !std::filesystem::exists(out / "manifest.json") ||
        json::parse(read_file(out / "manifest.json")).at("status") != "running") {
      WARN("kill " << i << ": the run had not started or had ended");
      continue;
    }
    const std::set<std::string> answered = recorded(out);
    const std::size_t sent_killed = server.request_count();
    const auto r = run_cli("resume " + out.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(comparable(out) == expected);
    // From the server's own log: what the resume sent.
    const auto log = server.requests();
    std::map<std::string, int> sent;
    for (std::size_t k = sent_before; k < log.size(); ++k) ++sent[user_message(log[k].json())];
    std::size_t again = 0;
    for (std::size_t k = sent_killed; k < log.size(); ++k) {
      const std::string u = user_message(log[k].json());
      CHECK(answered.count(u) == 0);  // never a request whose answer was recorded
      again += sent[u] > 1;
    }
    for (const auto& [u, n] : sent) CHECK(n <= 2);
    CHECK(again <= 6);  // at most one poll's requests were in flight
    if (i == 0) {
      CHECK(answered.count(in_flight) == 0);
      CHECK(sent[in_flight] == 2);
      ++in_flight_checked;
    }
    // The resumed run is itself reproducible.
    const auto rep = run_cli(fmt::format("replay {} --out {} -q", out.string(), (tmp.path() / "rep").string()));
    CHECK_THAT(rep.output, Catch::Contains("reproduced byte for byte"));
    std::filesystem::remove_all(tmp.path() / "rep");
    ++resumed;
    std::filesystem::remove_all(out);
  }
  WARN(resumed << " of 20 kills landed in a running run and were resumed");
  CHECK(in_flight_checked == 1);
  CHECK(resumed >= 18);  // all but the kill in the first 100 ms, which may come before the directory exists
}
