/**
 * @file replay.hpp
 * @brief The "replay" LLM backend: answers from a recorded calls.jsonl
 *        (plain or compressed, cassette format 1 or 2).
 *
 * The plugin is a declaration: its parameter schema marks `cassette` with
 * "x-arcmas-cassette", and the host reads that cassette and answers every
 * request of the backend from it, looked up by the SHA-256 of its canonical
 * text, as `arcmas replay` answers a whole run. complete() is never asked by
 * such a host; asked, it says so.
 */
#pragma once

#include <string>

#include "arcmas/plugin.hpp"

namespace arcmas::plugins {

class ReplayBackend : public sdk::LlmBackend {
 public:
  ReplayBackend(const sdk::Params& params, const sdk::Context& context, sdk::Host& host);
  Reply complete(const std::string& request_json) override;

 private:
  std::string cassette_;
};

}  // namespace arcmas::plugins
