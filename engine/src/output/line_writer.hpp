// An append-only text file written in whole lines. Lines are buffered and
// written at least every 100 ms of wall time, when the buffer grows large,
// and at close, so a stopped run leaves only complete lines behind, a full
// disk leaves the file cut back to its last whole line, and SIGKILL can at
// worst leave the last line unterminated (see write_whole). A file named
// *.gz or *.zst is written as one compressed stream, flushed at each flush
// and ended at close (see codec/compression.hpp): SIGKILL can then at worst
// leave a torn block after the last flush, and readers drop it.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "base/sha256.hpp"
#include "codec/compression.hpp"

namespace arcmas {

class ResumeGate;

class LineWriter {
 public:
  /** With @p resume, the file is the killed run's: its content is kept and
   *  what this writer produces is checked against it through the gate (see
   *  resume_gate.hpp) before anything is appended; a compressed file is
   *  then written anew as one stream holding the kept lines, so that it
   *  goes on as a single stream. @p level: the compression level (0: the
   *  codec's default), for a compressed file. */
  explicit LineWriter(const std::filesystem::path& path, ResumeGate* resume = nullptr, int level = 0);
  ~LineWriter();
  LineWriter(const LineWriter&) = delete;
  LineWriter& operator=(const LineWriter&) = delete;

  /** Append @p line and a newline. */
  void line(std::string_view line);
  /** Append text that is already whole lines, each ending in a newline. */
  void lines(std::string_view text);
  /** Flush if 100 ms of wall time have passed since the last flush. */
  void flush_if_due();
  /** Write out everything buffered; after a failed write every later call
   *  throws the same error, so the file never gets a gap. */
  void flush();
  void close();
  const std::filesystem::path& path() const { return path_; }
  /** A compressed file's bytes depend on where it is flushed (each flush
   *  ends a block); a plain file's do not. */
  bool compressed() const { return encoder_ != nullptr; }
  /** After close(): the file's size and SHA-256, hashed as its bytes were
   *  written, when this writer wrote all of it (not a resumed file, none
   *  cut back after a failed write); else nullopt, and a reader hashes the
   *  file itself. */
  std::optional<FileHash> written_hash() const;

 private:
  void write_whole(const char* data, std::size_t n);
  void write_to_disk(const char* data, std::size_t n);
  void write_block_to_disk(const char* data, std::size_t n);
  void write_piece(const char* data, std::size_t n);  // all of it, or cut back to where it began
  void catch_up();                                    // resuming and the gate open: cut the torn tail, write what was held
  void restart_stream();                              // catch_up of a compressed file: the kept lines as a new stream
  ResumeGate* resume_{nullptr};
  std::uint64_t produced_{0};              // resuming: bytes this writer has produced
  std::uint64_t kept_{0};                  // resuming: bytes of the killed run's file that are kept
  const std::string* kept_text_{nullptr};  // resuming: the lines they hold (the gate's)
  std::string held_;                       // resuming: new bytes produced while the gate was shut
  bool caught_up_{true};
  std::filesystem::path path_;
  int fd_{-1};
  std::uint64_t offset_{0};  // bytes on disk, always at a line end
  std::string buffer_;
  std::unique_ptr<StreamEncoder> encoder_;  // a compressed file's, else null
  std::string block_;                       // the compressed bytes being written, reused
  std::string error_;
  Sha256 written_;            // the bytes on disk, in order, while hash_known_
  bool hash_known_{false};
  bool closed_{false};
  std::chrono::steady_clock::time_point last_flush_;
};

}  // namespace arcmas
