/**
 * @file replay.hpp
 * @brief The "replay" LLM backend: answers from a recorded calls.jsonl
 *        (plain or compressed, cassette format 1 or 2).
 *
 * Each request is looked up by the SHA-256 of its canonical text (see
 * arcmas/toolkit/request_hash.hpp); a request recorded several times gets its answers in
 * recorded order. A request that was never recorded stops the run.
 */
#pragma once

#include <cstddef>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "arcmas/plugin.hpp"

namespace arcmas::plugins {

class ReplayBackend : public sdk::LlmBackend {
 public:
  ReplayBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);

  /** Thread-safe: the cursor per hash is guarded by a mutex. */
  Reply complete(const std::string& request_json) override;

  /** Number of recorded calls loaded. */
  std::size_t size() const { return count_; }

 private:
  struct Recorded {
    bool ok{true};
    bool fatal{false};
    std::string text;
    std::string error;
    std::optional<sdk::llm::Reason> reason;
    double latency_s{0.0};
    unsigned attempts{1};
  };
  std::unordered_map<std::string, std::vector<Recorded>> calls_;
  std::unordered_map<std::string, std::size_t> next_;  // guarded by mutex_
  std::mutex mutex_;
  std::size_t count_{0};
};

}  // namespace arcmas::plugins
