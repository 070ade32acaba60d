// An append-only text file written in whole lines. Lines are buffered and
// written at least every 100 ms of wall time, when the buffer grows large,
// and at close, so a killed run leaves only complete lines behind.
#pragma once

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace arcmas {

class LineWriter {
 public:
  explicit LineWriter(const std::filesystem::path& path);
  ~LineWriter();
  LineWriter(const LineWriter&) = delete;
  LineWriter& operator=(const LineWriter&) = delete;

  /** Append @p line and a newline. */
  void line(std::string_view line);
  /** Append text that is already whole lines, each ending in a newline. */
  void lines(std::string_view text);
  /** Flush if 100 ms of wall time have passed since the last flush. */
  void flush_if_due();
  /** Write out everything buffered. */
  void flush();
  void close();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_{nullptr};
  std::string buffer_;
  std::chrono::steady_clock::time_point last_flush_;
};

}  // namespace arcmas
