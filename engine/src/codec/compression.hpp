// Compressed output files. A compressed file is a sequence of independent
// members (gzip members, or zstd frames), each holding whole lines; a file
// of concatenated members is an ordinary .gz or .zst file to gzip, zstd and
// pandas. Each flush of a writer is one member, so a killed run leaves at
// most one torn member at the end, which readers drop along with its lines.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace arcmas {

enum class Compression { none, gzip, zstd };

/** "none", "gzip", "zstd". */
const char* compression_name(Compression c);
/** The inverse of compression_name; nullopt for any other text. */
std::optional<Compression> parse_compression(std::string_view name);
/** The file-name suffix: "", ".gz", ".zst". */
const char* compression_suffix(Compression c);
/** What a file name's suffix says it holds. */
Compression compression_of(const std::filesystem::path& file);

/** Turns blocks of whole lines into members, one member per call. The
 *  compressor's state is made once and reset between members, and @p out
 *  keeps its capacity, so a writer that reuses both allocates only when a
 *  block is larger than every one before it. */
class MemberEncoder {
 public:
  explicit MemberEncoder(Compression c);
  ~MemberEncoder();
  MemberEncoder(const MemberEncoder&) = delete;
  MemberEncoder& operator=(const MemberEncoder&) = delete;

  /** Replace @p out with one member holding @p n bytes of @p data. */
  void encode(const char* data, std::size_t n, std::string& out);

 private:
  struct State;
  Compression kind_;
  std::unique_ptr<State> state_;
};

/** The readable part of a file's bytes: the whole lines it holds. */
struct DecodedText {
  std::string text;             // whole lines, each ending in a newline
  std::uint64_t kept_bytes{0};  // bytes of the file that hold them
  std::uint64_t torn_bytes{0};  // bytes after them: a torn line or member
};

/** Decode @p raw, the bytes of a file compressed as @p c (none: plain
 *  text). A member that ends early or does not decode ends the readable
 *  part, as does a last line without its newline. */
DecodedText decode_text(const std::string& raw, Compression c);

}  // namespace arcmas
