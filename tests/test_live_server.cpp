// End-to-end against a real llama.cpp `llama-server` (label live_server).
//
// The server is built by tools/llama-peer.sh and serves a tiny qwen2 model
// whose weights are random (tools/llama-peer/tiny_model.py). What this
// proves is the wiring, not control quality: the openai_compat backend's
// requests are accepted by the server our users run, a poll's six calls
// are served together, the answers are constrained by the server's grammar
// for the output schema, everything the agents could not use falls through
// under its reason, the guard holds the safety overrides, and the run
// replays byte for byte with the server gone. The model's answers are noise
// inside the grammar; no figure here says anything about a real model.
// Two benchmarks of the campaign-wide request budget follow: a sweep of 8 B
// runs within a budget of the server's 4 slots (against the same sweep
// uncapped), and a pool of two servers, one of them killed mid-sweep.
//
// Without a prepared server (`tools/llama-peer.sh prepare`) the test warns
// and stops; in CI (CI set) that is a failure.
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
using nlohmann::json;

namespace {

struct Peer {
  std::string server;
  std::string model;
};

/** The server and model tools/llama-peer.sh prepared, if it did. */
std::optional<Peer> peer_from_script() {
  const auto r = run_command("bash '" + (source_dir() / "tools" / "llama-peer.sh").string() + "' paths 2>&1");
  if (r.exit_code != 0) return std::nullopt;
  Peer p;
  std::istringstream in(r.output);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("server=", 0) == 0) p.server = line.substr(7);
    if (line.rfind("model=", 0) == 0) p.model = line.substr(6);
  }
  if (p.server.empty() || p.model.empty()) return std::nullopt;
  return p;
}

/** The prepared peer, or nothing after a skip (a failure under CI). */
std::optional<Peer> prepared_peer() {
  if (auto p = peer_from_script()) return p;
  skip_test(
      "llama-server is not prepared (run 'tools/llama-peer.sh prepare'; .ci/run does); "
      "the live-server test is not run");
  return std::nullopt;
}

/** A TCP port on 127.0.0.1 that nothing listens on right now. */
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  socklen_t len = sizeof a;
  REQUIRE(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0);
  ::close(fd);
  return ntohs(a.sin_port);
}

/** llama-server as a child process: started, waited for until /health
 *  answers 200, and stopped (SIGTERM, then SIGKILL) on stop() or at the
 *  end of the scope. */
class LlamaServer {
 public:
  LlamaServer(const Peer& peer, std::vector<std::string> args, const std::filesystem::path& log)
      : port_(free_port()), log_(log) {
    // One thread: the server shares the machine's cores with the runs, and
    // llama.cpp's threads wait for each other at every step of the graph
    // by spinning, so a second thread that has lost its core to a run
    // stalls the first (tens of times slower on a loaded machine). One
    // thread is enough for the tiny model.
    std::vector<std::string> all = {"-m", peer.model, "--host", "127.0.0.1", "--port", std::to_string(port_), "-t", "1"};
    all.insert(all.end(), args.begin(), args.end());
    const auto t0 = std::chrono::steady_clock::now();
    pid_ = spawn_process(peer.server, all, log);
    REQUIRE(pid_ > 0);
    httplib::Client client("127.0.0.1", port_);
    client.set_connection_timeout(1);
    while (true) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        FAIL("llama-server exited before it was ready:\n"
             << tail());
      }
      if (auto res = client.Get("/health"); res && res->status == 200) break;
      if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(120)) FAIL("llama-server not ready in 120 s:\n"
                                                                                  << tail());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    startup_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  ~LlamaServer() { stop(); }
  LlamaServer(const LlamaServer&) = delete;
  LlamaServer& operator=(const LlamaServer&) = delete;

  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 100 && waitpid(pid_, &status, WNOHANG) != pid_; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (waitpid(pid_, &status, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
    pid_ = -1;
  }
  /** SIGKILL: the server dies with its requests in flight. */
  void kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  std::string base_url() const { return fmt::format("http://127.0.0.1:{}/v1", port_); }
  double startup_s() const { return startup_s_; }
  std::string tail() const {
    const std::string text = read_file(log_);
    return text.size() > 3000 ? text.substr(text.size() - 3000) : text;
  }

 private:
  int port_;
  std::filesystem::path log_;
  int pid_{-1};
  double startup_s_{0.0};
};

std::vector<json> jsonl(const std::filesystem::path& p) {
  std::vector<json> out;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(json::parse(line));
  return out;
}

std::size_t code_points(const std::string& s) {
  return static_cast<std::size_t>(std::count_if(s.begin(), s.end(), [](char c) { return (c & 0xC0) != 0x80; }));
}

/** The fall-through reason an answer text earns, worked out here from the
 *  operator output schema (schemas/operator_output.schema.json), without the
 *  plugin's parser: "" when the answer is usable. */
std::string reason_of(const std::string& text) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception&) {
    return "malformed_json";
  }
  if (!doc.is_object()) return "schema";
  if (doc.contains("intensity") && doc["intensity"].is_number()) {
    const double x = doc["intensity"].get<double>();
    if (!(x >= 0.0 && x <= 100.0)) return "out_of_range";
  }
  const std::set<std::string> keys = {"mode", "intensity", "rationale"};
  for (const auto& [k, v] : doc.items())
    if (!keys.count(k)) return "schema";
  for (const auto& k : keys)
    if (!doc.contains(k)) return "schema";
  if (!doc["mode"].is_string()) return "schema";
  const auto mode = doc["mode"].get<std::string>();
  if (mode != "IDLE" && mode != "ACTIVE" && mode != "SATURATED") return "schema";
  if (!doc["intensity"].is_number_integer() &&
      !(doc["intensity"].is_number_float() && doc["intensity"].get<double>() == std::floor(doc["intensity"].get<double>())))
    return "schema";
  if (!doc["rationale"].is_string() || code_points(doc["rationale"].get<std::string>()) > 200) return "schema";
  return "";
}

const std::vector<std::string> kReasons = {"transport", "timeout", "http_status", "malformed_json",
                                           "schema", "out_of_range", "too_large"};

std::string backend_set(const std::string& base_url, const std::string& extra = "") {
  return fmt::format("--set 'llm_backends.operator={{plugin: openai_compat, base_url: \"{}\", model: tiny{}}}'",
                     base_url, extra);
}

double wall_seconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST_CASE("B on Case IIB against llama-server with a tiny random-weight model: wiring, grammar, guard, replay") {
  const auto peer = prepared_peer();
  if (!peer) return;
  WARN("model: " << peer->model << " (random weights: a wiring test, not a model)");
  TempDir tmp("live-server");
  const auto run_dir = tmp.path() / "live";
  double run_wall = 0;
  {
    LlamaServer server(*peer, {"-c", "16384", "-np", "6"}, tmp.path() / "server.log");
    WARN("server ready in " << fmt::format("{:.1f}", server.startup_s()) << " s");
    CommandResult r;
    run_wall = wall_seconds([&] {
      r = run_cli(fmt::format("run {} {} --out {} -q --set duration=1800 {}", scenario("case_iib").string(),
                              scenario("llm_mas_b").string(), run_dir.string(), backend_set(server.base_url())));
    });
    INFO(r.output);
    INFO(server.tail());
    REQUIRE(r.exit_code == 0);
  }  // the server stops here

  // The server took every field of every request without a warning or an
  // error: its log has no line at level W or E once it listens.
  {
    std::istringstream log(read_file(tmp.path() / "server.log"));
    std::string line;
    bool listening = false;
    int complaints = 0;
    while (std::getline(log, line)) {
      if (line.find("listening on") != std::string::npos) listening = true;
      std::istringstream words(line);
      std::string stamp, level;
      words >> stamp >> level;
      if (listening && (level == "W" || level == "E")) {
        ++complaints;
        UNSCOPED_INFO(line);
      }
    }
    CHECK(listening);
    CHECK(complaints == 0);
  }

  const auto manifest = json::parse(read_file(run_dir / "manifest.json"));
  CHECK(manifest.at("status") == "complete");
  const auto m = read_metrics(run_dir);

  // Every call was answered: 30 polls of 6 agents, each an HTTP 200.
  const auto calls = jsonl(run_dir / "llm" / "calls.jsonl");
  CHECK(calls.size() == 180);
  CHECK(m.at("llm_calls") == 180);
  CHECK(m.at("llm_polls") == 180);
  std::map<std::pair<std::string, double>, std::string> reason_by_call;
  std::map<std::string, int> expected_reasons;
  std::map<double, std::vector<double>> latency_by_poll;
  for (const auto& c : calls) {
    INFO(c.dump());
    CHECK(c.at("status") == "ok");
    CHECK(c.at("plugin") == "openai_compat");
    const std::string reason = reason_of(c.at("response").get<std::string>());
    reason_by_call[{c.at("agent").get<std::string>(), c.at("t").get<double>()}] = reason;
    if (!reason.empty()) ++expected_reasons[reason];
    latency_by_poll[c.at("t").get<double>()].push_back(c.at("latency_s").get<double>());
  }
  CHECK(m.at("fallthroughs_transport") == 0);
  CHECK(m.at("fallthroughs_timeout") == 0);
  CHECK(m.at("fallthroughs_http_status") == 0);
  CHECK(m.at("fallthroughs_too_large") == 0);

  // The fall-through counters match the call log reason by reason, and each
  // agent's line names the reason its call earned.
  for (const auto& reason : kReasons) {
    INFO(reason);
    CHECK(m.at("fallthroughs_" + reason) == expected_reasons[reason]);
  }
  // Each agent's parameters as the run resolved them; the safety overrides
  // are the agents with safety_override set (tc_0 and cc_3000).
  std::map<std::string, json> params;
  for (const auto& a : manifest.at("config").at("agents")) params[a.at("name")] = a.at("params");
  std::map<std::string, int> answered_modes;
  int guard_recount = 0;
  int polls = 0;
  for (const auto& e : std::filesystem::directory_iterator(run_dir / "agents")) {
    const std::string agent = e.path().stem().string();
    const bool override_agent = params.at(agent).value("safety_override", false);
    double u_prev = std::nan("");
    for (const auto& line : jsonl(e.path())) {
      const auto& d = line.at("detail");
      INFO(agent << ": " << d.dump());
      ++polls;
      const auto it = reason_by_call.find({agent, d.at("t").get<double>()});
      REQUIRE(it != reason_by_call.end());
      CHECK(d.at("fallback") == !it->second.empty());
      if (!it->second.empty()) CHECK(d.at("fallback_reason") == it->second);
      const double u = d.at("u_request").get<double>();
      CHECK(u >= 0.0);
      CHECK(u <= 100.0);
      if (d.at("mode").is_string()) {
        ++answered_modes[d.at("mode").get<std::string>()];
        // What the answer asked for, worked out here from its mode and
        // intensity (Lever A on 0..100 with the agent's u_idle and
        // u_saturate), u_extra, the 10 %/min slew over the 60 s poll and the
        // clip. The first poll slews from the initial MV: there the log's
        // own u_answered is taken.
        const auto& p = params.at(agent);
        const double u_idle = p.at("u_idle").get<double>();
        const double u_sat = p.at("u_saturate").get<double>();
        double asked = d.at("u_answered").get<double>();
        if (!std::isnan(u_prev)) {
          const double step = p.at("rate_max").get<double>() / 100.0 * 100.0;  // % of the span per minute, 60 s
          const std::string mode = d.at("mode").get<std::string>();
          const double target = mode == "IDLE"        ? u_idle
                                : mode == "SATURATED" ? u_sat
                                                      : u_idle + d.at("intensity").get<int>() / 100.0 * (u_sat - u_idle);
          asked = std::clamp(target + d.at("u_extra").get<double>(), 0.0, 100.0);
          asked = std::clamp(std::clamp(asked, u_prev - step, u_prev + step), 0.0, 100.0);
          CHECK(d.at("u_answered").get<double>() == Approx(asked).margin(1e-9));
        }
        if (override_agent) {
          // The guard's tolerance: one whole-percent step of the span.
          const bool differs = std::abs(asked - u) > 0.01 * std::abs(u_sat - u_idle) + 1e-9;
          CHECK(d.at("guard_applied") == differs);
          if (differs) ++guard_recount;
        } else {
          CHECK(u == asked);  // no guard: what was asked is what was sent
        }
      } else {
        CHECK(d.at("u_answered").is_null());
        CHECK(d.at("guard_applied") == false);
      }
      u_prev = u;
    }
  }
  CHECK(polls == 180);
  CHECK(m.at("guard_overrides") == guard_recount);

  // u stays within [0, 100] in every sample.
  const auto rows = read_csv(run_dir / "trajectory.csv");
  REQUIRE(rows.size() > 1);
  for (const char* col : {"u1", "u2"}) {
    const auto c = std::find(rows[0].begin(), rows[0].end(), col) - rows[0].begin();
    REQUIRE(c < static_cast<long>(rows[0].size()));
    for (std::size_t i = 1; i < rows.size(); ++i) {
      const double u = std::stod(rows[i][c]);
      CHECK(u >= 0.0);
      CHECK(u <= 100.0);
    }
  }

  // The figures the closing note asks for: wall times and the answer mix.
  std::vector<double> all_latencies, poll_sums, poll_max;
  for (const auto& [t, ls] : latency_by_poll) {
    all_latencies.insert(all_latencies.end(), ls.begin(), ls.end());
    double sum = 0;
    for (double l : ls) sum += l;
    poll_sums.push_back(sum);
    poll_max.push_back(*std::max_element(ls.begin(), ls.end()));
  }
  std::sort(all_latencies.begin(), all_latencies.end());
  std::sort(poll_sums.begin(), poll_sums.end());
  std::sort(poll_max.begin(), poll_max.end());
  const auto med = [](const std::vector<double>& v) { return v[v.size() / 2]; };
  std::string mix;
  for (const auto& [mode, n] : answered_modes) mix += fmt::format("{} {}, ", mode, n);
  for (const auto& [reason, n] : expected_reasons)
    if (n > 0) mix += fmt::format("fell through as {} {}, ", reason, n);
  WARN(fmt::format(
      "run of 30 polls x 6 calls: {:.1f} s wall, {:.2f} s per poll; a call's latency: median {:.2f} s; "
      "a poll's slowest call: median {:.2f} s; the sum of a poll's six latencies: median {:.2f} s",
      run_wall, run_wall / 30.0, med(all_latencies), med(poll_max), med(poll_sums)));
  WARN("answers: " << mix << "guard overrides " << guard_recount);
  // At least some answers were usable: the grammar, not luck, shapes them.
  CHECK(answered_modes.size() >= 1);

  // Replay with the server stopped: byte for byte.
  const auto replayed = tmp.path() / "replayed";
  const auto rr = run_cli(fmt::format("replay {} --out {}", run_dir.string(), replayed.string()));
  INFO(rr.output);
  CHECK(rr.exit_code == 0);
  CHECK_THAT(rr.output, Catch::Contains("reproduced byte for byte"));
  CHECK(read_file(replayed / "trajectory.csv") == read_file(run_dir / "trajectory.csv"));
  CHECK(read_file(replayed / "metrics.json") == read_file(run_dir / "metrics.json"));
}

TEST_CASE("llama-server with one slot and no prompt cache answers the same requests the same way") {
  const auto peer = prepared_peer();
  if (!peer) return;
  TempDir tmp("live-server-determinism");
  LlamaServer server(*peer, {"-c", "4096", "-np", "1", "--no-cache-prompt"}, tmp.path() / "server.log");
  // Two runs of the same inputs at temperature 0 (the backend's default),
  // five polls each, the prompt cache off on the client side too. One slot
  // serves the six calls of a poll one after another: the deadlines are
  // wide, so that no answer is late. The answers are cut at 40 tokens,
  // where some of them are still open: the server's own truncation must
  // fall through as malformed_json, the same way in both runs.
  std::vector<std::filesystem::path> runs;
  for (const char* name : {"first", "second"}) {
    const auto dir = tmp.path() / name;
    const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=300 --set llm_deadline=600 {}",
                                       scenario("case_iib").string(), scenario("llm_mas_b").string(), dir.string(),
                                       backend_set(server.base_url(),
                                                   ", cache_prompt: false, read_timeout_s: 600, max_tokens: 40")));
    INFO(r.output);
    INFO(server.tail());
    REQUIRE(r.exit_code == 0);
    const auto m = read_metrics(dir);
    int cut = 0;
    for (const auto& c : jsonl(dir / "llm" / "calls.jsonl"))
      if (reason_of(c.at("response").get<std::string>()) == "malformed_json") ++cut;
    CHECK(m.at("fallthroughs_malformed_json") == cut);
    CHECK(m.at("fallthroughs") == cut);
    WARN(name << " run: " << cut << " of 30 answers cut at 40 tokens fell through as malformed_json");
    runs.push_back(dir);
  }
  const auto a = jsonl(runs[0] / "llm" / "calls.jsonl");
  const auto b = jsonl(runs[1] / "llm" / "calls.jsonl");
  REQUIRE(a.size() == 30);
  REQUIRE(b.size() == a.size());
  // The calls of one poll are made together and logged in the order they
  // finish, so compare them by request.
  std::map<std::string, std::string> answer_a, answer_b;
  for (const auto& c : a) answer_a[c.at("request_hash")] = c.at("response");
  for (const auto& c : b) answer_b[c.at("request_hash")] = c.at("response");
  CHECK(answer_a.size() == 30);
  for (const auto& [hash, answer] : answer_a) {
    INFO("request " << hash);
    CHECK(answer_b[hash] == answer);
  }
  CHECK(read_file(runs[0] / "trajectory.csv") == read_file(runs[1] / "trajectory.csv"));
  CHECK(read_file(runs[0] / "metrics.json") == read_file(runs[1] / "metrics.json"));
}

namespace {

/** A campaign of B on Case IIB over seeds 1..@p seeds, @p duration_s
 *  long, against @p backend (a YAML flow mapping). */
std::filesystem::path live_campaign(const std::filesystem::path& dir, const std::string& name, int seeds,
                                    int duration_s, const std::string& backend) {
  std::string list;
  for (int s = 1; s <= seeds; ++s) list += (s > 1 ? ", " : "") + std::to_string(s);
  const auto p = dir / (name + ".yaml");
  write_file(p, fmt::format("name: {}\nscenarios: [{}]\narchitectures: [{}]\nseeds: [{}]\n"
                            "set: [\"duration={}\", \"llm_backends.operator={}\"]\n",
                            name, scenario("case_iib").string(), scenario("llm_mas_b").string(), list, duration_s,
                            backend));
  return p;
}

/** The whole lines of a file a killed process may have left torn. */
std::vector<json> whole_lines(const std::filesystem::path& p) {
  std::vector<json> out;
  if (!std::filesystem::exists(p)) return out;
  std::istringstream in(drop_torn_tail(read_file(p)));
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(json::parse(line));
  return out;
}

/** What a sweep's runs did, read from their cassettes and agent logs, so
 *  that a sweep stopped part way is counted as far as it got. */
struct SweepCalls {
  std::size_t runs{0};
  std::size_t complete{0};
  std::size_t calls{0};
  std::size_t timeouts{0};      // calls that missed the poll's deadline
  std::size_t fallthroughs{0};  // polls whose agent fell back to its rule, for any reason
  std::map<std::string, std::size_t> reasons;
  double service_s{0};  // summed model latency: from the request sent to its answer
  double longest_s{0};
  std::size_t prompt_tokens{0};
  std::size_t cached_tokens{0};
  std::map<std::string, std::size_t> by_endpoint;
  double mean_service_s() const { return calls ? service_s / static_cast<double>(calls) : 0.0; }
  std::size_t answered_by(const std::string& url) const {
    const auto it = by_endpoint.find(url);
    return it == by_endpoint.end() ? 0 : it->second;
  }
};

SweepCalls sweep_calls(const std::filesystem::path& out) {
  SweepCalls s;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(out / "runs", ec)) {
    if (!e.is_directory()) continue;
    ++s.runs;
    if (std::filesystem::exists(e.path() / "metrics.json")) ++s.complete;
    for (const auto& c : whole_lines(e.path() / "llm" / "calls.jsonl")) {
      if (!c.contains("request_hash")) continue;
      ++s.calls;
      const double l = c.value("model_latency_s", 0.0);
      s.service_s += l;
      s.longest_s = std::max(s.longest_s, l);
      if (c.value("status", std::string()) != "ok" && c.value("error", std::string()).rfind("timeout", 0) == 0)
        ++s.timeouts;
      s.prompt_tokens += c.value("prompt_tokens", 0);
      s.cached_tokens += c.value("cached_tokens", 0);
      ++s.by_endpoint[c.value("endpoint", std::string())];
    }
    for (const auto& f : std::filesystem::directory_iterator(e.path() / "agents", ec))
      for (const auto& line : whole_lines(f.path())) {
        const auto& d = line.at("detail");
        if (!d.value("fallback", false)) continue;
        ++s.fallthroughs;
        ++s.reasons[d.value("fallback_reason", std::string("?"))];
      }
  }
  return s;
}

std::string reasons_text(const SweepCalls& s) {
  std::string out;
  for (const auto& [reason, n] : s.reasons) out += fmt::format("{}{} {}", out.empty() ? "" : ", ", reason, n);
  return out.empty() ? "none" : out;
}

/** The busy share the sweep's summary gives the endpoint @p url, in %. */
double busy_share(const std::string& output, const std::string& url) {
  const auto at = output.find("requests to " + url + ":");
  if (at == std::string::npos) return -1;
  const auto line = output.substr(at, output.find('\n', at) - at);
  const auto pct = line.find("% busy");
  if (pct == std::string::npos) return -1;
  const auto start = line.rfind(' ', pct);
  return std::stod(line.substr(start + 1, pct - start - 1));
}

/** Replay every run of a sweep with no server: the number of runs that
 *  reproduced byte for byte. */
std::size_t replay_runs(const std::filesystem::path& out, const std::filesystem::path& scratch) {
  std::size_t same = 0;
  for (const auto& e : std::filesystem::directory_iterator(out / "runs")) {
    if (!e.is_directory()) continue;
    const auto into = scratch / e.path().filename();
    const auto r = run_cli(fmt::format("replay {} --out {}", e.path().string(), into.string()));
    INFO(e.path().filename().string() << ": " << r.output);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));
    if (r.exit_code == 0 && r.output.find("reproduced byte for byte") != std::string::npos) ++same;
  }
  return same;
}

/** The 1-minute load average, printed beside every wall time: the machine
 *  may be shared. */
std::string load_average() {
  const std::string text = read_file("/proc/loadavg");
  return text.substr(0, text.find(' '));
}

/** The sweep as a child process, stopped (SIGTERM, which the runner passes
 *  on to its workers) if it is still running after @p limit_s. */
struct BoundedSweep {
  double wall_s{0};
  bool stopped{false};
  int exit_code{-1};
};

BoundedSweep bounded_sweep(const std::filesystem::path& campaign, const std::filesystem::path& out, double limit_s,
                           const std::filesystem::path& log) {
  const auto t0 = std::chrono::steady_clock::now();
  const int pid = spawn_process(cli_path().string(), {"sweep", campaign.string(), "--out", out.string(), "-j", "8"}, log);
  REQUIRE(pid > 0);
  BoundedSweep b;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!b.stopped && now >= limit_s) {
      ::kill(pid, SIGTERM);
      b.stopped = true;
      b.wall_s = now;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!b.stopped) b.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  b.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return b;
}

}  // namespace

// The benchmark: 8 B runs of a 1 200 s Case IIB (20 polls x 6
// agents x 8 runs = 960 calls) with --jobs 8 against one server with 4
// slots. Within a budget of the server's slots no request waits in the
// server's queue, so none is made late by it; without one, the 48 requests
// of 8 runs' polls all go out at once. The uncapped sweep is stopped at the
// budget sweep's wall time (if it has not ended by then), so both fit the
// CI's time, and is reported as far as it got.
TEST_CASE("a sweep of 8 B runs within a budget of the server's 4 slots: no queueing fall-through, slots busy, "
          "wall near the ideal, and the uncapped sweep beside it") {
  const auto peer = prepared_peer();
  if (!peer) return;
  TempDir tmp("live-server-budget");
  LlamaServer server(*peer, {"-c", "16384", "-np", "4"}, tmp.path() / "server.log");
  const auto backend = [&](const std::string& extra) {
    return fmt::format("{{plugin: openai_compat, base_url: '{}', model: tiny{}}}", server.base_url(), extra);
  };

  const auto capped_campaign = live_campaign(tmp.path(), "capped", 8, 1200, backend(", max_in_flight: 4"));
  const std::string load_before = load_average();
  CommandResult r;
  const double capped_wall = wall_seconds([&] {
    r = run_cli(fmt::format("sweep {} --out {} -j 8 2>&1", capped_campaign.string(), (tmp.path() / "capped").string()));
  });
  INFO(r.output);
  INFO(server.tail());
  REQUIRE(r.exit_code == 0);
  const SweepCalls capped = sweep_calls(tmp.path() / "capped");
  const double ideal_s = static_cast<double>(capped.calls) * capped.mean_service_s() / 4.0;
  const double busy = busy_share(r.output, server.base_url());
  WARN(fmt::format(
      "budget 4, --jobs 8: {} of 8 runs complete, {} calls, {} timeouts, fall-throughs {} ({}), wall {:.1f} s, "
      "ideal {:.1f} s ({:.2f}x), mean service {:.3f} s (longest {:.2f} s), slots {:.0f}% busy, prompt tokens "
      "{:.0f} a call of which {:.0f}% cached; load average {} before, {} after",
      capped.complete, capped.calls, capped.timeouts, capped.fallthroughs, reasons_text(capped), capped_wall, ideal_s,
      capped_wall / ideal_s, capped.mean_service_s(), capped.longest_s, busy,
      static_cast<double>(capped.prompt_tokens) / static_cast<double>(std::max<std::size_t>(1, capped.calls)),
      100.0 * static_cast<double>(capped.cached_tokens) / static_cast<double>(std::max<std::size_t>(1, capped.prompt_tokens)),
      load_before, load_average()));
  CHECK(capped.complete == 8);
  CHECK(capped.calls == 960);
  CHECK(capped.timeouts == 0);  // no answer made late by a queue
  CHECK(busy >= 90);
  CHECK(capped_wall <= 1.2 * ideal_s);

  // Every run replays byte for byte from its cassette, with no server.
  CHECK(replay_runs(tmp.path() / "capped", tmp.path() / "capped-replayed") == 8);

  const auto uncapped_campaign = live_campaign(tmp.path(), "uncapped", 8, 1200, backend(""));
  const std::string load_uncapped = load_average();
  const BoundedSweep u =
      bounded_sweep(uncapped_campaign, tmp.path() / "uncapped", capped_wall, tmp.path() / "uncapped.log");
  INFO(read_file(tmp.path() / "uncapped.log"));
  const SweepCalls uncapped = sweep_calls(tmp.path() / "uncapped");
  WARN(fmt::format(
      "uncapped, --jobs 8: {} after {:.1f} s: {} of 8 runs complete, {} calls, {} timeouts, fall-throughs {} ({}), "
      "mean latency {:.3f} s (longest {:.2f} s), against the budget's {:.3f} s; load average {} before, {} after",
      u.stopped ? "stopped at the budget sweep's wall time" : "finished", u.wall_s, uncapped.complete, uncapped.calls,
      uncapped.timeouts, uncapped.fallthroughs, reasons_text(uncapped), uncapped.mean_service_s(), uncapped.longest_s,
      capped.mean_service_s(), load_uncapped, load_average()));
  if (!u.stopped) CHECK(u.exit_code == 0);
  CHECK(uncapped.calls > 0);
  // Uncapped, the requests beyond the slots wait in the server's own queue,
  // and that wait is inside each call's latency.
  CHECK(uncapped.mean_service_s() > 2.0 * capped.mean_service_s());
}

// A pool of two servers with two slots each. Four runs split their 240
// calls between them; in a second sweep the first server is killed
// (SIGKILL) a quarter of the way in, and its requests go to the other.
TEST_CASE("a pool of two llama-servers: the requests split, and one killed mid-sweep loses no run") {
  const auto peer = prepared_peer();
  if (!peer) return;
  TempDir tmp("live-server-pool");
  std::optional<LlamaServer> a;
  a.emplace(*peer, std::vector<std::string>{"-c", "8192", "-np", "2"}, tmp.path() / "a.log");
  LlamaServer b(*peer, {"-c", "8192", "-np", "2"}, tmp.path() / "b.log");
  const std::string a_url = a->base_url();
  const std::string b_url = b.base_url();
  const std::string backend = fmt::format(
      "{{plugin: openai_compat, model: tiny, endpoints: [{{base_url: '{}', max_in_flight: 2}}, {{base_url: '{}', "
      "max_in_flight: 2}}]}}",
      a_url, b_url);
  {
    const auto campaign = live_campaign(tmp.path(), "split", 4, 600, backend);
    CommandResult r;
    const std::string load_before = load_average();
    const double wall = wall_seconds([&] {
      r = run_cli(fmt::format("sweep {} --out {} -j 4 2>&1", campaign.string(), (tmp.path() / "split").string()));
    });
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const SweepCalls s = sweep_calls(tmp.path() / "split");
    const double share_a = static_cast<double>(s.answered_by(a_url)) / static_cast<double>(std::max<std::size_t>(1, s.calls));
    WARN(fmt::format("pool split: {} of {} calls to the first server ({:.0f}%), {} to the second; {} timeouts, "
                     "fall-throughs {} ({}); wall {:.1f} s, mean service {:.3f} s; load average {} before, {} after",
                     s.answered_by(a_url), s.calls, 100 * share_a, s.answered_by(b_url), s.timeouts, s.fallthroughs,
                     reasons_text(s), wall, s.mean_service_s(), load_before, load_average()));
    CHECK(s.complete == 4);
    CHECK(s.calls == 240);
    CHECK(s.timeouts == 0);
    CHECK(share_a >= 0.4);
    CHECK(share_a <= 0.6);
    CHECK(replay_runs(tmp.path() / "split", tmp.path() / "split-replayed") == 4);
  }
  {
    const auto campaign = live_campaign(tmp.path(), "kill", 4, 600, backend);
    const auto log = tmp.path() / "kill.log";
    const std::string load_before = load_average();
    const auto t0 = std::chrono::steady_clock::now();
    const int pid = spawn_process(cli_path().string(),
                                  {"sweep", campaign.string(), "--out", (tmp.path() / "kill").string(), "-j", "4"}, log);
    REQUIRE(pid > 0);
    // A quarter of the calls made, then the first server is killed.
    const auto until = t0 + std::chrono::seconds(300);
    while (sweep_calls(tmp.path() / "kill").calls < 60 && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::size_t before_kill = sweep_calls(tmp.path() / "kill").calls;
    a->kill();
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string output = read_file(log);
    INFO(output);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    const SweepCalls s = sweep_calls(tmp.path() / "kill");
    WARN(fmt::format("first server killed after {} calls: {} of 4 runs complete, {} calls, {} answered by the first, "
                     "{} by the second, {} timeouts, fall-throughs {} ({}); wall {:.1f} s; load average {} before, {} after",
                     before_kill, s.complete, s.calls, s.answered_by(a_url), s.answered_by(b_url), s.timeouts,
                     s.fallthroughs, reasons_text(s), wall, load_before, load_average()));
    CHECK(before_kill < 240);  // the kill came mid-sweep
    CHECK(s.complete == 4);
    CHECK(s.calls == 240);
    CHECK(s.answered_by(b_url) > s.answered_by(a_url));
    CHECK(s.reasons.count("transport") == 0);  // no call was lost with the server
    CHECK(replay_runs(tmp.path() / "kill", tmp.path() / "kill-replayed") == 4);
  }
}
