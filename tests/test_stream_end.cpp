// Whether a decoded file ends as a finished writer leaves it
// (DecodedText::ended): every stream ended with its checksum and nothing
// after it, or, plain, nothing after the last newline. A complete run's
// readers refuse a file that does not (stops_short says how it stops).
#include <catch2/catch.hpp>

#include "codec/compression.hpp"
#include "codec/output_file.hpp"

using arcmas::Compression;

TEST_CASE("a finished stream is ended, one flushed but not finished or one cut is not") {
  for (Compression c : {Compression::gzip, Compression::zstd}) {
    DYNAMIC_SECTION(arcmas::compression_name(c)) {
      const std::string f = std::string("f.jsonl") + arcmas::compression_suffix(c);  // the suffix says the codec
      const std::string text = "t,x\n0,1.5\n2,1.25\n";
      const std::string whole = arcmas::compress_text(text, c);
      auto d = arcmas::decode_text(whole, c);
      CHECK(d.text == text);
      CHECK(d.ended);
      CHECK(arcmas::stops_short(f, d).empty());
      // Two finished streams one after the other, as the earlier format wrote.
      CHECK(arcmas::decode_text(whole + whole, c).ended);
      // An empty text still has its stream's end.
      CHECK(arcmas::decode_text(arcmas::compress_text("", c), c).ended);
      // Flushed at a line end but never finished: every line reads, and
      // the stream has no end (a killed or failed run's file).
      arcmas::StreamEncoder enc(c);
      std::string flushed;
      enc.encode(text.data(), text.size(), flushed);
      d = arcmas::decode_text(flushed, c);
      CHECK(d.text == text);
      CHECK(d.torn_bytes == 0);
      CHECK_FALSE(d.ended);
      CHECK(arcmas::stops_short(f, d) == f + ": its " + arcmas::compression_name(c) + " stream stops short, without its end");
      // Cut inside the stream's end.
      d = arcmas::decode_text(whole.substr(0, whole.size() - 2), c);
      CHECK(d.text == text);
      CHECK_FALSE(d.ended);
      CHECK_THAT(arcmas::stops_short(f, d),
                 Catch::StartsWith(f + ": its ") && Catch::Contains("bytes after its last whole line"));
      CHECK_FALSE(arcmas::decode_text(std::string(), c).ended);
    }
  }
}

TEST_CASE("a plain file is ended when nothing follows its last newline") {
  CHECK(arcmas::decode_text("a\nb\n", Compression::none).ended);
  CHECK(arcmas::decode_text("", Compression::none).ended);
  const auto d = arcmas::decode_text("a\nb", Compression::none);
  CHECK_FALSE(d.ended);
  CHECK(arcmas::stops_short("f.jsonl", d) == "f.jsonl: 1 bytes after its last whole line (byte 2) are a torn line");
}
