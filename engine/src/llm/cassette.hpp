// The cassette llm/calls.jsonl: every LLM call of a run (the request, the
// raw answer, the latencies), one JSON object per line, in format 1 or 2
// (see arcmas/toolkit/cassette_format.hpp), plain or compressed (through the
// codec floor). The router writes it while a run records, and reads it back
// in two ways: to resume a killed run (its calls found by simulated time
// and caller) and to replay a run (its calls found by request hash).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/abi.h"
#include "arcmas/toolkit/cassette_format.hpp"
#include "base/sha256.hpp"

namespace arcmas {

class BackgroundLineWriter;
class ResumeGate;

/** One recorded call, as its line holds it. */
struct CassetteCall {
  std::optional<double> t;  // the simulated time [s], when the line has one
  std::string caller;       // the value of its "agent", "controller" or "supervisor"
  std::string hash;         // "request_hash"
  std::string line;         // the line as read (format 2: its request compacted)
  std::string response, error, reason;
  int32_t status{ARCMAS_ERROR};
  double model_latency_s{0};
  std::optional<unsigned> attempts;
  /** The server's token counts where the line has them. */
  std::optional<std::int64_t> prompt_tokens, cached_tokens;
  /** The reason of a recorded error as its ABI code: the one its line
   *  names, else the one its error text reads as; none for an answer. */
  int32_t reason_code() const;
};

/** What a backend answers for a call, as the router takes it. */
struct CassetteAnswer {
  int32_t status{ARCMAS_ERROR};
  int32_t reason{ARCMAS_LLM_REASON_NONE};  // of an error, as its ABI code
  std::string text, error;
  double latency_s{0};
  unsigned attempts{0};
  std::optional<std::int64_t> prompt_tokens, cached_tokens;
};

class Cassette {
 public:
  /** The cassette in @p file, every line checked: a std::runtime_error
   *  "<file>:<line>: <why>" (or "cannot read the cassette: ...") for a line
   *  that is not a recorded call, a header that is not on the first line or
   *  of an unknown format, a format-2 reference to nothing an earlier line
   *  holds, or a file that holds no call. */
  static std::unique_ptr<Cassette> read_file(const std::filesystem::path& file);
  /** The complete lines of a killed run's cassette, @p text: a torn last
   *  line, and any line that is not a call at a simulated time, are left
   *  out; nothing is refused. */
  static std::unique_ptr<Cassette> read_killed_run(const std::string& text);

  std::size_t size() const { return calls_.size(); }
  const std::filesystem::path& file() const { return file_; }
  /** Lines whose request_hash is not the hash of their own request. */
  std::size_t mismatched_hashes() const { return mismatched_; }

  /** Resuming: the next call recorded at @p t_s for @p caller, in recorded
   *  order; nullptr when there is none left. Thread-safe. */
  const CassetteCall* next_at(double t_s, const std::string& caller);
  /** Replaying: the answer recorded for the next call of request @p hash,
   *  in recorded order, as a backend gives it (an error's text left out, a
   *  too_large answer's error saying so); a FATAL answer naming the hash
   *  and @p request's last user message when none is left. Thread-safe. */
  CassetteAnswer answer(const std::string& hash, const nlohmann::json& request);

  /** The cassette a run writes: format 1, or with @p deduplicate format 2
   *  (its header line first, long repeated contents written once). */
  class Writer {
   public:
    /** @p resume: the killed run's file, kept and checked through the gate
     *  (see output/line_writer.hpp). */
    Writer(const std::filesystem::path& path, ResumeGate* resume, bool deduplicate, int compression_level);
    ~Writer();
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;
    /** Format 2: write() reads each request's tree to compact it (format 1
     *  ignores the tree, which may then be null). */
    bool deduplicates() const { return deduplicate_; }
    /** Write the call @p line whose request, @p request, is its text at
     *  [@p request_at, +@p request_size). Deduplicating, the request is
     *  compacted in the order lines are written; a @p recorded line (the
     *  killed run's, already compacted) is written as it is but still
     *  enters the table, so the table is the one a reader builds. With
     *  @p hash_at, the line's request_hash is 64 placeholder characters
     *  there, to be the request's SHA-256: filled in on the writer's
     *  thread (BackgroundLineWriter::LineHash); never when deduplicating. */
    void write(std::string& line, const nlohmann::json& request, std::size_t request_at, std::size_t request_size,
               bool recorded, std::optional<std::size_t> hash_at = std::nullopt);
    /** Pass the lines written so far on to the file's writer thread,
     *  without waiting for them to reach the file; with @p batch, only once
     *  they make a batch (BackgroundLineWriter::hand_over). */
    void hand_over(bool batch = false);
    /** Wait until every line written so far is in the file. */
    void flush();
    void close();
    /** After close(): the file's size and hash, taken as it was written
     *  (LineWriter::written_hash). */
    std::optional<FileHash> written_hash() const;

   private:
    std::unique_ptr<BackgroundLineWriter> out_;  // the bytes written and hashed off the caller's thread
    bool deduplicate_{false};
    cassette::MessageTable messages_;
  };

 private:
  Cassette() = default;
  void add(CassetteCall call);

  std::filesystem::path file_;
  std::vector<CassetteCall> calls_;
  std::size_t mismatched_{0};
  std::mutex mutex_;  // guards the cursors
  std::map<std::pair<double, std::string>, std::vector<std::size_t>> by_time_;
  std::map<std::pair<double, std::string>, std::size_t> time_cursor_;
  std::unordered_map<std::string, std::vector<std::size_t>> by_hash_;
  std::unordered_map<std::string, std::size_t> hash_cursor_;
};

}  // namespace arcmas
