// A LineWriter fed through a thread of its own: the caller appends lines to
// a buffer and marks the end of each window of LLM calls (hand_over); the
// buffer goes to the thread then, or, for lines whose answers a re-execution
// gives again (an in-process stand-in's, a cassette's), once it holds a
// batch of some hundred KB, so that a window of a few such cheap calls does
// not cost a wake-up of the thread each. The thread writes the buffers in
// the order they were handed over, hashing them as LineWriter does, and
// flushes a compressed file at every window's end as an inline LineWriter
// would, so the file and its hash are byte for byte those of a LineWriter
// written inline and flushed at each window. The caller then does not wait
// on the kernel or the hash (on two cores that is wall time). A fixed set of
// buffers is made up front: when every one waits to be written the caller
// waits for one.
//
// What is on disk trails the last hand-over by the buffers still queued
// (the trajectory's writer trails by more), and the last window by the
// batch being filled; flush() waits for them. A killed run therefore leaves
// whole lines up to some hand-over, and at worst a torn last line, as
// LineWriter does. A write error of the thread is thrown, as it was thrown
// there, by the caller's next hand-over, flush() or close().
//
// A line may leave a SHA-256 of part of itself to the thread (LineHash):
// 64 placeholder characters the thread overwrites with the hex digest
// before the line is hashed into the file or written, so what is on disk
// is the line the caller would have written with the digest in place.
//
// Resuming a killed run, the writer writes inline: the resume gate then
// refuses a difference at the hand-over that produced it, before anything more
// is asked of a backend.
#pragma once

#include <condition_variable>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "base/sha256.hpp"
#include "output/line_writer.hpp"

namespace arcmas {

class ResumeGate;

class BackgroundLineWriter {
 public:
  /** As LineWriter's; with @p resume no thread is started. */
  explicit BackgroundLineWriter(const std::filesystem::path& path, ResumeGate* resume = nullptr, int level = 0);
  /** Writes what is left and stops the thread (errors are lost: call close()). */
  ~BackgroundLineWriter();
  BackgroundLineWriter(const BackgroundLineWriter&) = delete;
  BackgroundLineWriter& operator=(const BackgroundLineWriter&) = delete;

  /** A SHA-256 a line leaves to the thread: the hex digest of its @c size
   *  bytes from @c of goes over the 64 characters at @c at (offsets in the
   *  line; the caller keeps the two spans apart, or the digest would be of
   *  the placeholder). */
  struct LineHash {
    std::size_t at{0}, of{0}, size{0};
  };

  /** Append @p line and a newline to the current buffer; with @p hash, the
   *  digest is filled in before the line reaches the file. */
  void line(std::string_view line, const LineHash* hash = nullptr);
  /** End a window: the current buffer goes to the thread, without waiting
   *  for the disk (inline: the file is flushed). With @p batch, only once it
   *  holds a batch: for lines a killed run loses nothing by, as resuming
   *  computes their answers again. */
  void hand_over(bool batch = false);
  /** Hand it over and wait until the thread has written everything. */
  void flush();
  /** Write everything, wait for it, and end the file. */
  void close();
  /** After close(): as LineWriter::written_hash. */
  std::optional<FileHash> written_hash() const { return file_.written_hash(); }
  bool threaded() const { return thread_.joinable(); }

 private:
  /** The lines of one hand-over and where its windows end. */
  struct Batch {
    std::string text;
    std::vector<std::size_t> ends;  // offsets in text; a compressed file is flushed at each
    std::vector<LineHash> hashes;   // offsets in text: digests still to fill in
  };
  static void fill(std::string& text, const LineHash& hash);
  void queue_current();
  void rethrow();  // the thread's first error, with mutex_ not held
  void work();

  LineWriter file_;
  Batch current_;

  // Shared with the thread.
  std::mutex mutex_;
  std::condition_variable wake_, returned_, idle_;
  std::vector<Batch> queue_;  // oldest first
  std::vector<Batch> spare_;  // written and emptied, for reuse
  bool busy_{false};  // a buffer is being written
  bool stop_{false};
  std::exception_ptr error_;

  std::thread thread_;
};

}  // namespace arcmas
