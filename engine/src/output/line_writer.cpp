#include "output/line_writer.hpp"

#include <fmt/format.h>

#include "config/config_error.hpp"

namespace arcmas {

namespace {
constexpr std::size_t kFlushBytes = 1 << 16;
constexpr auto kFlushInterval = std::chrono::milliseconds(100);
}  // namespace

LineWriter::LineWriter(const std::filesystem::path& path) : path_(path) {
  std::filesystem::create_directories(path.parent_path());
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw RunError(fmt::format("{}: cannot open for writing", path.string()));
  // No stdio buffer of its own: each flush of ours is one write(2) of whole
  // lines, so a process killed between two writes leaves no partial line.
  std::setvbuf(file_, nullptr, _IONBF, 0);
  buffer_.reserve(kFlushBytes * 2);
  last_flush_ = std::chrono::steady_clock::now();
}

LineWriter::~LineWriter() {
  try {
    close();
  } catch (...) {
    // A destructor cannot report; whoever wanted to know called close().
  }
}

void LineWriter::line(std::string_view text) {
  buffer_.append(text);
  buffer_.push_back('\n');
  if (buffer_.size() >= kFlushBytes) {
    flush();
    return;
  }
  flush_if_due();
}

void LineWriter::lines(std::string_view text) {
  buffer_.append(text);
  if (buffer_.size() >= kFlushBytes) flush();
}

void LineWriter::flush_if_due() {
  if (!buffer_.empty() && std::chrono::steady_clock::now() - last_flush_ >= kFlushInterval) flush();
}

void LineWriter::flush() {
  if (!file_) return;
  if (!buffer_.empty()) {
    if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size())
      throw RunError(fmt::format("{}: write failed", path_.string()));
    buffer_.clear();
  }
  std::fflush(file_);
  last_flush_ = std::chrono::steady_clock::now();
}

void LineWriter::close() {
  if (!file_) return;
  std::FILE* f = file_;
  try {
    flush();
  } catch (...) {
    std::fclose(f);
    file_ = nullptr;
    throw;
  }
  std::fclose(f);
  file_ = nullptr;
}

}  // namespace arcmas
