// trajectory.csv, written by a thread of its own. The simulation hands over
// raw rows (numbers and winner indices) in blocks; the writer thread turns
// them into text and writes whole lines, so formatting overlaps the
// integration. The file is the same as if it had been written inline: one
// writer, rows in order. Blocks are handed over at least every 50 ms of
// wall time and lines flushed at least every 100 ms, so a killed run leaves
// only complete lines. A writer owns a fixed set of blocks, made up front:
// formatted blocks go back to the simulation for reuse, and when every
// block waits to be formatted the simulation waits for one. Queuing rows
// allocates nothing.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "output/line_writer.hpp"
#include "output/shortest_double.hpp"

namespace arcmas {

class ResumeGate;

class TrajectoryWriter {
 public:
  /** @p columns: the numeric columns then one "<mv>_winner" per MV;
   *  @p n_winners: how many trailing columns are winners; @p elements: the
   *  names winner indices refer to; @p resume and @p compression_level as
   *  for LineWriter. @p significant_digits > 0: every number but the time
   *  column "t" is written rounded to that many significant digits (see
   *  write_rounded), else each is the shortest text that reads back. */
  TrajectoryWriter(const std::filesystem::path& path, const std::vector<std::string>& columns,
                   std::size_t n_winners, std::vector<std::string> elements, ResumeGate* resume = nullptr,
                   int compression_level = 0, int significant_digits = 0);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  /** Queue one row: n_values numbers and n_winners winner indices (-1: none). */
  void row(const double* values, const int32_t* winners);
  /** Hand over the current block if it is old enough (cheap to call often). */
  void tick();
  /** Write everything queued and wait until it is on disk. */
  void flush();
  /** flush(), then end the file (a compressed one gets its stream's end). */
  void close();
  /** A write error of the writer thread, rethrown in the caller's thread. */
  void check() const;

 private:
  struct Block {
    std::vector<double> values;
    std::vector<int32_t> winners;
    std::size_t rows{0};
  };
  struct Cell {
    double value{0};
    bool valid{false};
    std::size_t length{0};
    char text[kShortestDoubleRoom];
    int digits{0};  // > 0: rounded to this many significant digits
  };

  void hand_over();
  void work();
  /** Write block @p b's lines into text_; returns their length. */
  std::size_t format(const Block& b);

  std::size_t n_values_, n_winners_;
  std::vector<std::string> elements_;
  LineWriter file_;
  Block current_;
  std::chrono::steady_clock::time_point last_handover_;

  // Shared with the writer thread.
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_, returned_;
  std::vector<Block> queue_;  // oldest first
  std::vector<Block> spare_;  // formatted and emptied, for hand_over to reuse
  bool busy_{false};
  bool stop_{false};
  std::string error_;

  // Writer thread only.
  std::vector<Cell> cells_;
  std::vector<char> text_;  // room for a full block's lines, made up front
  std::thread thread_;
};

}  // namespace arcmas
