// The host side of LLM calls: the backends named in `llm_backends`, each a
// plugin instance or a recorded cassette; the deadline of a window of calls;
// and the cassette llm/calls.jsonl (llm/cassette.hpp), which records every
// call (request, raw response, wall-clock latency) so a run can be resumed
// or replayed. The router has three modes: live (every call to the
// backends), resume (the calls a killed run recorded answered from its
// cassette by time and caller, then the backends) and replay (every call
// answered from a cassette by request hash). Any plugin may be a caller
// (an agent, a controller, a supervisor): each registers once and gets its
// own reply storage, so the calls of one window may come from several
// threads at once.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "arcmas/abi.h"
#include "arcmas/time.hpp"
#include "arcmas/toolkit/canonical_json.hpp"
#include "config/document.hpp"
#include "llm/cassette.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"

namespace arcmas {

class ResumeGate;

/** Who asks; recorded in the cassette with the caller's name. */
enum class LlmCallerKind { agent,
                           controller,
                           supervisor };

/** Replay mode: every backend answered from one recorded cassette. */
struct LlmReplay {
  std::filesystem::path cassette;
  /** The recorded run's manifest "plugins": the entries of its llm roles
   *  describe, in the replay's manifest, what answered the calls then. */
  nlohmann::json recorded_plugins = nlohmann::json::array();
};

class LlmRouter {
 public:
  /** Create every backend of `/llm_backends` in @p doc. A backend whose
   *  plugin marks a parameter "x-arcmas-cassette" in its schema is
   *  answered by the router from the cassette that parameter names, by
   *  request hash. With @p replay, no backend plugin is loaded: every call
   *  is answered from @p replay's cassette (ConfigError, naming the line,
   *  for a cassette that is not one). */
  LlmRouter(Document& doc, PluginLoader& loader, std::uint64_t seed, const LlmReplay* replay = nullptr);
  ~LlmRouter();

  /** Register a caller before the run; returns its id for call(). Callers
   *  are written to the cassette in the order they registered. */
  std::size_t add_caller(LlmCallerKind kind, const std::string& name);

  bool empty() const { return backends_.empty(); }
  bool has_backend(const std::string& name) const { return backends_.count(name) != 0; }
  std::vector<std::string> backend_names() const {
    std::vector<std::string> out;
    for (const auto& [name, unused] : backends_) out.push_back(name);
    return out;
  }
  /** Whether a call to @p backend may wait on I/O: false for a backend
   *  answered from a cassette and for a plugin whose parameter schema says
   *  "x-arcmas-in-process": true (it computes its answer in the process and
   *  never waits); true otherwise, and for a name no backend has. */
  bool may_block(const std::string& backend) const {
    const auto it = backends_.find(backend);
    return it == backends_.end() || (!it->second.cassette && !it->second.in_process);
  }
  /** Wall-clock budget of one poll [s]; a later answer becomes an error. */
  void set_deadline_s(double s) { deadline_s_ = s; }
  /** Start writing calls to @p path (llm/calls.jsonl of the run directory);
   *  resuming, through @p resume. Each window's lines are on disk before
   *  the window's callers go on, so no record of an answer is written
   *  before the answer's own cassette line. With @p deduplicate, the
   *  cassette is format 2 (see llm/cassette.hpp). */
  void record_to(const std::filesystem::path& path, ResumeGate* resume = nullptr, bool deduplicate = false,
                 int compression_level = 0);
  /** Resuming: answer the calls @p cassette_text recorded (complete lines)
   *  from it instead of the backends, matched by time, caller and request
   *  hash; every later call goes to the backends. A call whose request
   *  differs from the recorded one at the same time and caller stops the
   *  run (FATAL) with both hashes. */
  void serve_recorded(const std::string& cassette_text);

  /** The calls made at one simulated instant by one tier (the agents' poll,
   *  a controller's step): they share one deadline, and their cassette
   *  lines are written in caller order when the window closes, even if a
   *  caller throws. close() reports a failed cassette write; closed by the
   *  destructor while a caller's exception unwinds, the window keeps that
   *  error for the next close() or flush(), since a destructor must not
   *  throw. */
  class Window {
   public:
    Window(LlmRouter& router, SimTime t) : router_(router) { router_.begin_window(t); }
    ~Window() {
      if (!closed_) router_.end_window_deferred();
    }
    void close() {
      closed_ = true;
      router_.end_window();
    }
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;

   private:
    LlmRouter& router_;
    bool closed_{false};
  };

  /** Answer @p caller's request through @p backend. Thread-safe across
   *  callers. The reply's strings stay valid until the caller's next call;
   *  a failed reply carries its reason as a code. */
  int32_t call(std::size_t caller, const std::string& backend, std::string_view request,
               arcmas_llm_reply2* reply);

  /** Requests sent to servers, retries included. */
  long calls_sent() const;
  /** What each backend was asked, for the manifest's wall-clock part (none
   *  of it is a result): {"<backend>": {"calls", "latency_s" (the sum of
   *  the host's wall-clock latencies), "prompt_tokens" and "cached_tokens"
   *  (sums over the "calls_with_tokens" whose answers gave them)}}. A call
   *  a resume answered from the killed run's cassette counts with its
   *  recorded figures. */
  nlohmann::json backend_use() const;
  /** Wait until every call so far is in the cassette. */
  void flush();
  /** After the run: flush and end the cassette (a compressed one gets its
   *  stream's end), so that its bytes are final; RunError if that fails.
   *  Returns the cassette's size and hash when they were taken as it was
   *  written (see LineWriter::written_hash). */
  std::optional<FileHash> close_recording();
  nlohmann::json plugin_list() const;

 private:
  struct Backend {
    std::string name;
    std::string plugin;                     // its plugin's name, as the document gives it
    std::unique_ptr<LlmInstance> instance;  // none when a cassette answers
    std::shared_ptr<Cassette> cassette;     // the cassette that answers, if one does
    bool stand_in{false};                   // its plugin's schema says "x-arcmas-stand-in"
    bool in_process{false};                 // its plugin's schema says "x-arcmas-in-process"
  };
  /** A backend's use in this run (backend_use()). */
  struct Use {
    long calls{0};
    double latency_s{0};
    long calls_with_tokens{0};
    std::int64_t prompt_tokens{0}, cached_tokens{0};
  };
  /** Count a call of @p backend; with mutex_ held. */
  void count_use(const std::string& backend, double latency_s, std::optional<std::int64_t> prompt_tokens,
                 std::optional<std::int64_t> cached_tokens);
  void begin_window(SimTime t);
  void end_window();
  void end_window_deferred() noexcept;
  void rethrow_deferred();

  /** A call's cassette line, pending until end_window writes the window's
   *  lines in caller order; a deduplicated cassette compacts its request
   *  then, in that order. */
  struct PendingLine {
    std::string line;
    nlohmann::json request;
    std::size_t request_at{0}, request_size{0};  // where the request's text is in line
    bool recorded{false};                        // resuming: the killed run's line, already compacted
    std::optional<std::size_t> hash_at;          // its request_hash is a placeholder there, to fill in
  };

  struct Slot {
    LlmCallerKind kind{LlmCallerKind::agent};
    std::string name;
    std::string text, error, hash;
    std::vector<PendingLine> cassette_lines;  // this window's calls
    std::vector<sdk::JsonMember> members;     // the request's top-level members (kept for their storage)
  };

  std::map<std::string, Backend> backends_;
  std::vector<Slot> slots_;
  double deadline_s_{30.0};
  SimTime window_t_{0};
  std::chrono::steady_clock::time_point window_start_{std::chrono::steady_clock::now()};
  mutable std::mutex mutex_;
  long calls_sent_{0};
  bool window_may_block_{false};  // a call of this window went to a backend that may_block()
  std::map<std::string, Use> use_;
  std::unique_ptr<Cassette::Writer> cassette_;
  std::unique_ptr<Cassette> recorded_;  // resuming: the killed run's calls
  std::optional<LlmReplay> replay_;     // replay mode
  std::string deferred_error_;
};

}  // namespace arcmas
