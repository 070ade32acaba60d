// Compressed output files: one stream flushed at whole lines that decodes
// back to the text, a torn tail dropped with the bytes that held it, files
// of the earlier one-member-per-flush format, and the LineWriter.
#include <catch2/catch.hpp>

#include "codec/output_file.hpp"
#include "output/line_writer.hpp"
#include "test_support.hpp"

using arcmas::Compression;

TEST_CASE("a stream flushed at whole lines decodes to the text, a torn block after the last flush is dropped") {
  for (Compression c : {Compression::gzip, Compression::zstd}) {
    DYNAMIC_SECTION(arcmas::compression_name(c)) {
      arcmas::StreamEncoder enc(c);
      const std::string a = "t,x\n0,1.5\n", b = "2,1.25\n4,1\n", torn = "6,0.5\n8,0.25\n";
      std::string m, file;
      enc.encode(a.data(), a.size(), m);
      file += m;
      enc.encode(b.data(), b.size(), m);
      file += m;
      const std::size_t whole = file.size();
      auto d = arcmas::decode_text(file, c);
      CHECK(d.text == a + b);
      CHECK(d.kept_bytes == whole);
      CHECK(d.torn_bytes == 0);
      enc.encode(torn.data(), torn.size(), m);
      const std::string cut = file + m.substr(0, m.size() - 3);
      d = arcmas::decode_text(cut, c);
      CHECK(d.text == a + b);
      CHECK(d.kept_bytes == whole);
      CHECK(d.torn_bytes == m.size() - 3);
      // Ended, the stream holds everything; cut inside its end, the last flush still reads.
      file += m;
      enc.finish(m);
      file += m;
      CHECK(arcmas::decode_text(file, c).text == a + b + torn);
      CHECK(arcmas::decode_text(file.substr(0, file.size() - 2), c).text == a + b + torn);
      CHECK(arcmas::decode_text(std::string(), c).text.empty());
      CHECK(arcmas::decode_text("not compressed\n", c).text.empty());
      CHECK_FALSE(arcmas::decode_text("not compressed\n", c).damage.empty());
      // The earlier format, one stream per flush, reads the same.
      const std::string members = arcmas::compress_text(a, c) + arcmas::compress_text(b, c);
      d = arcmas::decode_text(members, c);
      CHECK(d.text == a + b);
      CHECK(d.kept_bytes == members.size());
    }
  }
  const auto plain = arcmas::decode_text("a\nb\nc", Compression::none);
  CHECK(plain.text == "a\nb\n");
  CHECK(plain.kept_bytes == 4);
  CHECK(plain.torn_bytes == 1);
}

TEST_CASE("compression levels: each codec's range, and the level is applied") {
  CHECK(arcmas::max_compression_level(Compression::gzip) == 9);
  CHECK(arcmas::max_compression_level(Compression::zstd) == 19);
  CHECK(arcmas::min_compression_level(Compression::zstd) == 1);
  CHECK_THROWS(arcmas::StreamEncoder(Compression::gzip, 10));
  CHECK_THROWS(arcmas::StreamEncoder(Compression::zstd, 20));
  std::string text;
  for (int i = 0; i < 20000; ++i) text += "{\"t\":" + std::to_string(i * 2) + ",\"mode\":\"hold\",\"u\":" + std::to_string(i % 97) + "}\n";
  for (Compression c : {Compression::gzip, Compression::zstd}) {
    const std::string fast = arcmas::compress_text(text, c, 1);
    const std::string slow = arcmas::compress_text(text, c, arcmas::max_compression_level(c));
    CHECK(arcmas::decode_text(slow, c).text == text);
    CHECK(slow != fast);
  }
}

TEST_CASE("a LineWriter of a .gz or .zst file writes one stream flushed at each flush, the file reads back whole") {
  arcmas::test::TempDir tmp("compression-writer");
  for (const char* name : {"log.jsonl.gz", "log.jsonl.zst", "log.jsonl"}) {
    DYNAMIC_SECTION(name) {
      const auto path = tmp.path() / name;
      std::string expected;
      {
        arcmas::LineWriter w(path);
        for (int i = 0; i < 5000; ++i) {
          const std::string line = "{\"t\":" + std::to_string(i * 2) + ",\"mode\":\"hold\"}";
          w.line(line);
          expected += line + "\n";
          if (i % 1000 == 999) w.flush();
        }
      }
      CHECK(arcmas::compression_of(path) == arcmas::compression_of(name));
      CHECK(arcmas::read_output_text(path) == expected);
      CHECK(arcmas::find_output(tmp.path(), "log.jsonl").filename() == name);
      CHECK(arcmas::find_output(tmp.path(), "other.jsonl").empty());
      CHECK(arcmas::output_name("agents/a.jsonl.zst") == "agents/a.jsonl");
      if (arcmas::compression_of(path) != Compression::none) {
        CHECK(std::filesystem::file_size(path) * 5 < expected.size());
        // One stream: no larger than the whole text compressed at once and a
        // flush's few bytes per flush.
        const auto once = arcmas::compress_text(expected, arcmas::compression_of(path)).size();
        CHECK(std::filesystem::file_size(path) <= once + 5 * 64);
      }
    }
  }
}

namespace {

// A stream of @p lines numbered lines, flushed every 7 lines and ended.
std::string flushed_stream(Compression c, int lines, std::string& text) {
  arcmas::StreamEncoder enc(c);
  std::string file, m, block;
  for (int i = 0; i < lines; ++i) {
    block += std::to_string(i * 2) + "," + std::to_string(i % 13) + ".25\n";
    if (i % 7 == 6 || i + 1 == lines) {
      enc.encode(block.data(), block.size(), m);
      file += m;
      text += block;
      block.clear();
    }
  }
  enc.finish(m);
  return file + m;
}

}  // namespace

TEST_CASE("a stream cut short anywhere is torn, never damaged, changed bytes are damage") {
  for (Compression c : {Compression::gzip, Compression::zstd}) {
    DYNAMIC_SECTION(arcmas::compression_name(c)) {
      std::string text;
      const std::string file = flushed_stream(c, 60, text);
      REQUIRE(arcmas::decode_text(file, c).text == text);
      REQUIRE(arcmas::decode_text(file, c).damage.empty());
      // What a killed writer leaves: any prefix of what it wrote.
      for (std::size_t n = 0; n < file.size(); ++n) {
        const auto d = arcmas::decode_text(file.substr(0, n), c);
        INFO("cut after " << n << " of " << file.size() << " bytes");
        CHECK(d.damage.empty());
        CHECK(text.compare(0, d.text.size(), d.text) == 0);
        CHECK(d.kept_bytes + d.torn_bytes == n);
      }
      // One byte changed, anywhere in a whole stream: the decoder stops or
      // the stream's checksum disagrees.
      std::size_t caught = 0, tried = 0;
      for (std::size_t at = 0; at < file.size(); at += 3) {
        std::string bad = file;
        bad[at] = static_cast<char>(bad[at] ^ 0x5a);
        const auto d = arcmas::decode_text(bad, c);
        ++tried;
        if (!d.damage.empty()) {
          ++caught;
        } else {
          // Not caught only where what is read is still true: a header's
          // time stamp changed, or a block's size made to reach past the
          // end, so that the file reads as cut short there.
          INFO("byte " << at << " changed");
          CHECK(text.compare(0, d.text.size(), d.text) == 0);
        }
      }
      INFO(caught << " of " << tried << " changes caught");
      CHECK(caught * 10 >= tried * 9);
      // Bytes after the end of the last stream that are not another stream.
      const auto trailing = arcmas::decode_text(file + "garbage after the end\n", c);
      CHECK(trailing.text == text);
      CHECK_THAT(trailing.damage, Catch::StartsWith("byte "));
    }
  }
}
