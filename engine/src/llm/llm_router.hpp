// The host side of LLM calls: the backends named in `llm_backends`, each a
// plugin instance; the poll deadline; and the cassette llm/calls.jsonl,
// which records every call (request, raw response, wall-clock latency) so a
// run can be replayed. Calls may arrive from several agent threads at once.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "arcmas/abi.h"
#include "arcmas/time.hpp"
#include "config/document.hpp"
#include "output/line_writer.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"

namespace arcmas {

class LlmRouter {
 public:
  /** Create every backend of `/llm_backends` in @p doc. @p n_callers is the
   *  number of agents that may call (each gets its own reply storage). */
  LlmRouter(Document& doc, PluginLoader& loader, std::uint64_t seed, std::size_t n_callers);
  ~LlmRouter();

  bool empty() const { return backends_.empty(); }
  /** Wall-clock budget of one poll [s]; a later answer becomes an error. */
  void set_deadline_s(double s) { deadline_s_ = s; }
  /** Start writing calls to @p path (llm/calls.jsonl of the run directory). */
  void record_to(const std::filesystem::path& path);

  /** The simulated time of the poll in progress (stamped into the cassette). */
  void begin_poll(SimTime t);
  /** Answer @p caller's request through @p backend. Thread-safe across
   *  callers. The reply's strings stay valid until the caller's next call. */
  int32_t call(std::size_t caller, const std::string& caller_name, const std::string& backend,
               const std::string& request, arcmas_llm_reply* reply);
  /** Write out the cassette lines of the last poll, in caller order. */
  void end_poll();

  /** Requests sent to servers, retries included. */
  long calls_sent() const;
  void flush();
  nlohmann::json plugin_list() const;

 private:
  struct Backend {
    std::string name;
    std::unique_ptr<LlmInstance> instance;
  };
  struct Slot {
    std::string text, error, hash;
    std::vector<std::string> cassette_lines;  // this poll's calls, pending until end_poll
  };

  std::map<std::string, Backend> backends_;
  std::vector<Slot> slots_;
  double deadline_s_{30.0};
  SimTime poll_t_{0};
  std::chrono::steady_clock::time_point poll_start_{std::chrono::steady_clock::now()};
  mutable std::mutex mutex_;
  long calls_sent_{0};
  std::unique_ptr<LineWriter> cassette_;
};

}  // namespace arcmas
