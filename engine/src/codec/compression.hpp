// Compressed output files. A writer keeps one compressed stream per file (a
// gzip member, or a zstd frame) and flushes it at each of its flushes, so
// the compressor keeps its history from block to block and everything up
// to a flush decodes whole, ending at a line end. A completed file is an
// ordinary .gz or .zst file to gzip, zstd and pandas. A killed run's file
// ends inside its stream, after the last flushed block and perhaps part of
// one more: readers keep the lines up to the last flush and drop the rest.
// Files of the earlier format, one member or frame per flush, are a
// sequence of streams and read the same way.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace arcmas {

/** The formats of codec/codec.hpp's registry, in its order. */
enum class Compression { none,
                         gzip,
                         zstd };

/** "none", "gzip", "zstd". */
const char* compression_name(Compression c);
/** The inverse of compression_name; nullopt for any other text. */
std::optional<Compression> parse_compression(std::string_view name);
/** The file-name suffix: "", ".gz", ".zst". */
const char* compression_suffix(Compression c);
/** What a file name's suffix says it holds. */
Compression compression_of(const std::filesystem::path& file);

/** The compression level a file is written at when none is chosen: the
 *  fastest of each codec (see the README's benchmark section). */
constexpr int kDefaultCompressionLevel = 1;
/** The levels a codec accepts: gzip 1-9, zstd 1-19; none: only 0. */
int min_compression_level(Compression c);
int max_compression_level(Compression c);

class BlockEncoder;  // codec/codec.hpp

/** One compressed stream, fed blocks of whole lines. Each block comes out
 *  flushed: the stream's bytes so far decode to every block given, and
 *  finish() ends the stream. The compressor is made once and @p out keeps
 *  its capacity, so a writer that reuses both allocates only when a block
 *  is larger than every one before it. */
class StreamEncoder {
 public:
  /** @p level 0: kDefaultCompressionLevel. */
  explicit StreamEncoder(Compression c, int level = 0);
  ~StreamEncoder();
  StreamEncoder(const StreamEncoder&) = delete;
  StreamEncoder& operator=(const StreamEncoder&) = delete;

  /** Replace @p out with the stream's next bytes: @p n bytes of @p data, flushed. */
  void encode(const char* data, std::size_t n, std::string& out);
  /** Replace @p out with the stream's last bytes; encode() after it starts a new stream. */
  void finish(std::string& out);

 private:
  std::unique_ptr<BlockEncoder> encoder_;
};

/** @p text as one whole compressed stream (for tools and tests). */
std::string compress_text(const std::string& text, Compression c, int level = 0);

/** The readable part of a file's bytes: the whole lines it holds. */
struct DecodedText {
  std::string text;             // whole lines, each ending in a newline
  std::uint64_t kept_bytes{0};  // bytes of the file that hold them
  std::uint64_t torn_bytes{0};  // bytes after them: a torn line or member
  /** Whether the file ends as a finished writer leaves it: every stream
   *  (gzip member, zstd frame) ended, with its checksum, and nothing after
   *  it; for plain text, nothing after the last newline. A killed or failed
   *  run's file may stop short; a complete run's may not. */
  bool ended{false};
  /** Empty, or why the bytes cannot be what a writer wrote (e.g. "byte
   *  1021844: invalid distance too far back"): a killed writer leaves its
   *  stream cut short, which decodes as far as it goes, but bytes that
   *  fail to decode, or a checksum that does not match, were changed
   *  afterwards. text then holds what came before the failure, and may
   *  hold changed lines too: only a stream's checksum, at its end, says. */
  std::string damage;
};

/** Decode @p raw, the bytes of a file compressed as @p c (none: plain
 *  text). The readable part ends at the last point where the stream was
 *  flushed (or ended) with a line end: a stream cut short keeps what
 *  precedes it, as a plain file keeps the lines before a last line without
 *  its newline. A stream that stops decoding before its bytes run out is
 *  damaged (see DecodedText::damage). */
DecodedText decode_text(const std::string& raw, Compression c);

}  // namespace arcmas
