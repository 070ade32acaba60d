// Compressed output files: members of whole lines that decode back to the
// text, a torn last member or line dropped with the bytes that held it, and
// the LineWriter writing one member per flush.
#include <catch2/catch.hpp>

#include "codec/output_file.hpp"
#include "output/line_writer.hpp"
#include "test_support.hpp"

using arcmas::Compression;

TEST_CASE("members of whole lines decode to the text; a torn last member is dropped whole") {
  for (Compression c : {Compression::gzip, Compression::zstd}) {
    DYNAMIC_SECTION(arcmas::compression_name(c)) {
      arcmas::MemberEncoder enc(c);
      const std::string a = "t,x\n0,1.5\n", b = "2,1.25\n4,1\n", torn = "6,0.5\n";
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
      file += m.substr(0, m.size() - 3);
      d = arcmas::decode_text(file, c);
      CHECK(d.text == a + b);
      CHECK(d.kept_bytes == whole);
      CHECK(d.torn_bytes == m.size() - 3);
      CHECK(arcmas::decode_text(std::string(), c).text.empty());
      CHECK(arcmas::decode_text("not compressed\n", c).text.empty());
    }
  }
  const auto plain = arcmas::decode_text("a\nb\nc", Compression::none);
  CHECK(plain.text == "a\nb\n");
  CHECK(plain.kept_bytes == 4);
  CHECK(plain.torn_bytes == 1);
}

TEST_CASE("a LineWriter of a .gz or .zst file writes one member per flush; the file reads back whole") {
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
      if (arcmas::compression_of(path) != Compression::none)
        CHECK(std::filesystem::file_size(path) * 5 < expected.size());
    }
  }
}
