// The cassette's writer thread (output/background_line_writer.hpp): the
// file and its hash are those of a LineWriter written inline, a write error
// of the thread reaches the caller, and a process killed while the thread
// writes leaves whole lines behind, a torn last one at worst.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "base/errors.hpp"
#include "base/sha256.hpp"
#include "codec/output_file.hpp"
#include "output/background_line_writer.hpp"
#include "output/line_writer.hpp"
#include "test_support.hpp"

using arcmas::test::read_file;
using arcmas::test::TempDir;

namespace {

/** Lines of many lengths, some longer than a hand-over buffer, as a
 *  cassette's are (a few KB each) and beyond. */
std::vector<std::string> sample_lines() {
  std::vector<std::string> lines;
  for (int i = 0; i < 3000; ++i) {
    const std::size_t n = i % 97 == 0 ? (1u << 20) + 13 * static_cast<std::size_t>(i) : 40 + (i * 7919) % 9000;
    std::string l = "{\"i\":" + std::to_string(i) + ",\"pad\":\"";
    l.append(n, static_cast<char>('a' + i % 26));
    l += "\"}";
    lines.push_back(std::move(l));
  }
  return lines;
}

/** Write @p lines with a flush after every @p per_flush of them; the
 *  writer thread is mostly handed them without waiting, as the router does. */
template <class Writer>
void write_all(Writer& w, const std::vector<std::string>& lines, std::size_t per_flush) {
  for (std::size_t i = 0; i < lines.size(); ++i) {
    w.line(lines[i]);
    if ((i + 1) % per_flush != 0) continue;
    if constexpr (std::is_same_v<Writer, arcmas::BackgroundLineWriter>) {
      if ((i + 1) % (7 * per_flush) == 0)
        w.flush();
      else
        w.hand_over();
    } else {
      w.flush();
    }
  }
  w.close();
}

}  // namespace

TEST_CASE("the writer thread's file and hash are those of a LineWriter written inline") {
  TempDir tmp("background-writer");
  const auto lines = sample_lines();
  for (const std::size_t per_flush : {std::size_t{1}, std::size_t{6}, std::size_t{1000}}) {
    for (const std::string name : {"calls.jsonl", "calls.jsonl.zst"}) {
      INFO(name << ", a flush every " << per_flush << " lines");
      const auto inline_path = tmp.path() / ("inline-" + std::to_string(per_flush)) / name;
      const auto thread_path = tmp.path() / ("thread-" + std::to_string(per_flush)) / name;
      arcmas::LineWriter inline_writer(inline_path);
      write_all(inline_writer, lines, per_flush);
      arcmas::BackgroundLineWriter thread_writer(thread_path);
      REQUIRE(thread_writer.threaded());
      write_all(thread_writer, lines, per_flush);

      const auto a = inline_writer.written_hash(), b = thread_writer.written_hash();
      REQUIRE(a);
      REQUIRE(b);
      CHECK(b->bytes == std::filesystem::file_size(thread_path));
      CHECK(b->sha256 == arcmas::sha256_file(thread_path));
      // (Texts of 50 MB are compared as booleans: Catch would print them.)
      if (name.ends_with(".zst")) {
        // A compressed stream's blocks end at the flushes; its text is the same.
        const bool same_text = arcmas::read_output_text(thread_path) == arcmas::read_output_text(inline_path);
        CHECK(same_text);
      } else {
        CHECK(b->sha256 == a->sha256);
        const bool same_bytes = read_file(thread_path) == read_file(inline_path);
        CHECK(same_bytes);
      }
    }
  }
}

TEST_CASE("a write error of the writer thread is thrown by the caller's next call") {
  // /dev/full takes the open and refuses every write with ENOSPC.
  arcmas::BackgroundLineWriter w("/dev/full");
  REQUIRE(w.threaded());
  w.line("{\"a\":1}");
  try {
    w.hand_over();  // the thread may not have written yet, or may have failed already
  } catch (const arcmas::RunError&) {
  }
  CHECK_THROWS_WITH(w.flush(), Catch::Contains("/dev/full: write failed"));
  w.line("{\"a\":2}");
  CHECK_THROWS_WITH(w.hand_over(), Catch::Contains("/dev/full: write failed"));
  CHECK_THROWS_WITH(w.close(), Catch::Contains("/dev/full: write failed"));
  CHECK_FALSE(w.written_hash());
}

TEST_CASE("a process killed while its writer thread writes leaves whole lines, a torn last one at worst") {
  TempDir tmp("background-writer-kill");
  const auto path = tmp.path() / "calls.jsonl";
  const auto lines = sample_lines();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // The lines over and over, a flush after every six, until killed.
    arcmas::BackgroundLineWriter w(path);
    for (std::size_t i = 0;; ++i) {
      w.line(lines[i % lines.size()]);
      if (i % 6 == 5) w.hand_over();
    }
  }
  // Killed once its thread has written a few MB, in the middle of writing.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  auto written = [&] {
    std::error_code ec;
    const auto n = std::filesystem::file_size(path, ec);
    return ec ? 0 : n;
  };
  while (written() <= (3u << 20) && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));

  const std::string text = read_file(path);
  REQUIRE(text.size() > (3u << 20));
  // But for a torn last line, what is on disk is whole lines, each as
  // written and in order; the torn one is the start of the next.
  const std::size_t whole = text.rfind('\n') + 1;
  std::size_t n = 0;
  for (std::size_t at = 0; at < whole; ++n) {
    const std::size_t end = text.find('\n', at);
    const std::string& expected = lines[n % lines.size()];
    if (text.compare(at, end - at, expected) != 0) FAIL("line " << n + 1 << " is not the line written");
    at = end + 1;
  }
  const std::string& next = lines[n % lines.size()];
  CHECK(text.size() - whole < next.size() + 1);
  CHECK(next.compare(0, text.size() - whole, text, whole, std::string::npos) == 0);
  CHECK(n > 100);
}

TEST_CASE("a compressed file's blocks end where the caller's windows end, however the windows are batched") {
  // A window of six lines of a few KB each, as a Case IIB window of
  // stand-in calls; the thread gets several windows at once, yet the
  // stream is the one an inline LineWriter flushed at every window writes.
  TempDir tmp("background-writer-blocks");
  std::vector<std::string> lines;
  for (const auto& l : sample_lines())
    if (l.size() < 10000) lines.push_back(l);
  for (const std::string name : {"calls.jsonl.zst", "calls.jsonl.gz"}) {
    INFO(name);
    const auto inline_path = tmp.path() / "inline" / name;
    const auto thread_path = tmp.path() / "thread" / name;
    {
      arcmas::LineWriter w(inline_path);
      std::string window;
      for (std::size_t i = 0; i < lines.size(); ++i) {
        window += lines[i] + '\n';
        if (i % 6 != 5) continue;
        w.lines(window);  // as the thread gives each window to its LineWriter
        w.flush();
        window.clear();
      }
      w.lines(window);
      w.close();
    }
    arcmas::BackgroundLineWriter w(thread_path);
    REQUIRE(w.threaded());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      w.line(lines[i]);
      if (i % 6 == 5) w.hand_over(i % 60 != 59);  // batched, but every tenth window handed over at once
    }
    w.close();
    const bool same_bytes = read_file(thread_path) == read_file(inline_path);
    CHECK(same_bytes);
  }
}

TEST_CASE("a digest left to the writer thread is filled in before the line is written") {
  // Lines that carry 64 placeholder characters and a span to hash: the file
  // must be the one written with every digest computed beforehand.
  TempDir tmp("line-hash");
  std::vector<std::string> lines, filled;
  std::vector<arcmas::BackgroundLineWriter::LineHash> hashes;
  for (int i = 0; i < 400; ++i) {
    const std::string body(static_cast<std::size_t>(50 + (i * 7919) % 20000), static_cast<char>('a' + i % 26));
    std::string l = "{\"i\":" + std::to_string(i) + ",\"h\":\"";
    const std::size_t at = l.size();
    l += std::string(64, '0') + "\",\"body\":\"";
    const std::size_t of = l.size();
    l += body + "\"}";
    hashes.push_back({at, of, body.size()});
    lines.push_back(l);
    std::string f = l;
    f.replace(at, 64, arcmas::sha256_hex(body));
    filled.push_back(f);
  }
  std::string expected;
  for (const auto& f : filled) expected += f + "\n";

  SECTION("threaded") {
    const auto path = tmp.path() / "thread.jsonl";
    arcmas::BackgroundLineWriter w(path);
    REQUIRE(w.threaded());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      // Every other line leaves its digest to the thread; the others carry it.
      if (i % 2 == 0) w.line(lines[i], &hashes[i]); else w.line(filled[i]);
      if (i % 9 == 8) w.hand_over(i % 2 == 0);
    }
    w.close();
    CHECK(read_file(path) == expected);
    CHECK(w.written_hash()->sha256 == arcmas::sha256_hex(expected));
  }
  SECTION("a span outside the line is refused before anything is queued") {
    arcmas::BackgroundLineWriter w(tmp.path() / "bad.jsonl");
    arcmas::BackgroundLineWriter::LineHash out{lines[0].size() - 10, 0, 5};
    CHECK_THROWS_AS(w.line(lines[0], &out), std::logic_error);
    arcmas::BackgroundLineWriter::LineHash past{0, 10, lines[0].size()};
    CHECK_THROWS_AS(w.line(lines[0], &past), std::logic_error);
    w.close();
    CHECK(read_file(tmp.path() / "bad.jsonl").empty());
  }
}
