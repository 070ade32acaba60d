#include "codec/compression.hpp"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace arcmas {

namespace {
constexpr int kGzipWindowBits = 15 + 16;        // a gzip wrapper, not zlib's
constexpr int kAutoDetectWindowBits = 15 + 32;  // inflate: gzip or zlib
}  // namespace

const char* compression_name(Compression c) {
  switch (c) {
    case Compression::none: return "none";
    case Compression::gzip: return "gzip";
    case Compression::zstd: return "zstd";
  }
  return "none";
}

std::optional<Compression> parse_compression(std::string_view name) {
  for (Compression c : {Compression::none, Compression::gzip, Compression::zstd})
    if (name == compression_name(c)) return c;
  return std::nullopt;
}

const char* compression_suffix(Compression c) {
  switch (c) {
    case Compression::none: return "";
    case Compression::gzip: return ".gz";
    case Compression::zstd: return ".zst";
  }
  return "";
}

Compression compression_of(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".gz") return Compression::gzip;
  if (ext == ".zst") return Compression::zstd;
  return Compression::none;
}

int min_compression_level(Compression c) { return c == Compression::none ? 0 : 1; }

int max_compression_level(Compression c) {
  switch (c) {
    case Compression::none: return 0;
    case Compression::gzip: return 9;
    case Compression::zstd: return 19;  // 20-22 need a window most readers refuse by default
  }
  return 0;
}

struct StreamEncoder::State {
  z_stream gz{};
  bool gz_ready{false};
  ZSTD_CCtx* zc{nullptr};
  ~State() {
    if (gz_ready) deflateEnd(&gz);
    if (zc) ZSTD_freeCCtx(zc);
  }
};

StreamEncoder::StreamEncoder(Compression c, int level) : kind_(c), state_(std::make_unique<State>()) {
  if (level == 0) level = kDefaultCompressionLevel;
  if (c != Compression::none && (level < min_compression_level(c) || level > max_compression_level(c)))
    throw std::invalid_argument(std::string(compression_name(c)) + ": no compression level " + std::to_string(level));
  if (c == Compression::gzip) {
    if (deflateInit2(&state_->gz, level, Z_DEFLATED, kGzipWindowBits, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw std::runtime_error("gzip: cannot initialise the compressor");
    state_->gz_ready = true;
  } else if (c == Compression::zstd) {
    state_->zc = ZSTD_createCCtx();
    if (!state_->zc) throw std::runtime_error("zstd: cannot initialise the compressor");
    ZSTD_CCtx_setParameter(state_->zc, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(state_->zc, ZSTD_c_checksumFlag, 1);
  }
}

StreamEncoder::~StreamEncoder() = default;

void StreamEncoder::encode(const char* data, std::size_t n, std::string& out) { run(data, n, false, out); }

void StreamEncoder::finish(std::string& out) { run(nullptr, 0, true, out); }

// Feed @p n bytes and flush (or end) the stream, growing @p out until the
// compressor has said everything.
void StreamEncoder::run(const char* data, std::size_t n, bool end, std::string& out) {
  out.clear();
  if (kind_ == Compression::none) {
    out.assign(data, n);
    return;
  }
  std::size_t room = n / 2 + 4096;
  if (kind_ == Compression::zstd) {
    ZSTD_inBuffer in{data, n, 0};
    for (;;) {
      const std::size_t at = out.size();
      out.resize(at + room);
      ZSTD_outBuffer o{out.data() + at, room, 0};
      const std::size_t left = ZSTD_compressStream2(state_->zc, &o, &in, end ? ZSTD_e_end : ZSTD_e_flush);
      if (ZSTD_isError(left)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(left));
      out.resize(at + o.pos);
      if (left == 0) return;
      room *= 2;
    }
  }
  z_stream& z = state_->gz;
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  z.avail_in = static_cast<uInt>(n);
  for (;;) {
    const std::size_t at = out.size();
    out.resize(at + room);
    z.next_out = reinterpret_cast<Bytef*>(out.data() + at);
    z.avail_out = static_cast<uInt>(room);
    const int rc = deflate(&z, end ? Z_FINISH : Z_SYNC_FLUSH);
    out.resize(at + room - z.avail_out);
    if (rc == Z_STREAM_ERROR) throw std::runtime_error("gzip: the compressor failed");
    // Done when all input is taken and the output buffer was not filled.
    if (end ? rc == Z_STREAM_END : (z.avail_in == 0 && z.avail_out > 0)) break;
    room *= 2;
  }
  if (end && deflateReset(&z) != Z_OK) throw std::runtime_error("gzip: cannot reset the compressor");
}

std::string compress_text(const std::string& text, Compression c, int level) {
  StreamEncoder enc(c, level);
  std::string out, tail;
  enc.encode(text.data(), text.size(), out);
  enc.finish(tail);
  return c == Compression::none ? text : out + tail;
}

namespace {

// The readable part is what the stream held at its last clean point: a
// flush or a stream's end (gzip: a byte-aligned block boundary; zstd: a
// block or frame end) at which the text decoded so far ends a line.
struct CleanPoint {
  std::size_t text{0};
  std::uint64_t bytes{0};
};

bool ends_a_line(const std::string& text) { return text.empty() || text.back() == '\n'; }

DecodedText decode_gzip(const std::string& raw) {
  DecodedText d;
  z_stream z{};
  if (inflateInit2(&z, kAutoDetectWindowBits) != Z_OK) throw std::runtime_error("gzip: cannot initialise");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  z.avail_in = static_cast<uInt>(raw.size());
  CleanPoint clean;
  char buf[1 << 16];
  while (z.avail_in > 0) {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    const int rc = inflate(&z, Z_BLOCK);  // returns at each block boundary
    d.text.append(buf, sizeof buf - z.avail_out);
    const std::uint64_t at = raw.size() - z.avail_in;
    if (rc == Z_STREAM_END) {
      if (ends_a_line(d.text)) clean = {d.text.size(), at};
      if (inflateReset(&z) != Z_OK) break;  // a member may follow
      continue;
    }
    if (rc != Z_OK) {
      // Cut short, inflate only runs out of input (Z_BUF_ERROR); anything
      // else is bytes no writer wrote: not gzip, a bad code, a bad checksum.
      if (rc != Z_BUF_ERROR)
        d.damage = "byte " + std::to_string(at) + ": " + (z.msg ? z.msg : "not gzip data");
      break;
    }
    const bool block_boundary = (z.data_type & 128) != 0 && (z.data_type & 7) == 0;
    if (block_boundary && at > 0 && ends_a_line(d.text)) clean = {d.text.size(), at};
  }
  inflateEnd(&z);
  d.text.resize(clean.text);
  d.kept_bytes = clean.bytes;
  d.torn_bytes = raw.size() - d.kept_bytes;
  return d;
}

std::uint32_t little_endian(const char* p, int n) {
  std::uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

// Walks the frames and blocks of the zstd format (RFC 8878) to know where
// each block ends, and decodes block by block.
class ZstdReader {
 public:
  explicit ZstdReader(const std::string& raw) : raw_(raw), ds_(ZSTD_createDStream()) {
    if (!ds_) throw std::runtime_error("zstd: cannot initialise");
  }
  ~ZstdReader() { ZSTD_freeDStream(ds_); }
  ZstdReader(const ZstdReader&) = delete;
  ZstdReader& operator=(const ZstdReader&) = delete;

  DecodedText read() {
    DecodedText d;
    CleanPoint clean;
    std::size_t pos = 0;
    while (pos < raw_.size() && frame(pos, d.text, clean)) {
    }
    d.text.resize(clean.text);
    d.kept_bytes = clean.bytes;
    d.torn_bytes = raw_.size() - d.kept_bytes;
    d.damage = std::move(damage_);
    return d;
  }

 private:
  static constexpr std::uint32_t kMagic = 0xFD2FB528;

  // False, and damage_ says why, for bytes no writer wrote.
  bool damaged(std::size_t at, const std::string& why) {
    damage_ = "byte " + std::to_string(at) + ": " + why;
    return false;
  }

  // One frame from @p pos; false when it is cut short or does not decode.
  bool frame(std::size_t& pos, std::string& text, CleanPoint& clean) {
    // A frame's first bytes, cut short, are a prefix of the magic number.
    const std::size_t have = std::min<std::size_t>(4, raw_.size() - pos);
    char magic[4];
    for (int i = 0; i < 4; ++i) magic[i] = static_cast<char>((kMagic >> (8 * i)) & 0xff);
    if (raw_.compare(pos, have, magic, have) != 0) return damaged(pos, "not a zstd frame");
    if (raw_.size() - pos < 6) return false;
    const auto fhd = static_cast<unsigned char>(raw_[pos + 4]);
    const bool single_segment = (fhd >> 5) & 1, checksum = (fhd >> 2) & 1;
    static constexpr int kDictIdSize[] = {0, 1, 2, 4};
    const int fcs_size[] = {single_segment ? 1 : 0, 2, 4, 8};
    std::size_t p = pos + 5 + (single_segment ? 0 : 1) + kDictIdSize[fhd & 3] + fcs_size[fhd >> 6];
    ZSTD_DCtx_reset(ds_, ZSTD_reset_session_only);
    if (p > raw_.size() || !feed(pos, p, text)) return false;
    for (;;) {
      if (raw_.size() - p < 3) return false;
      const std::uint32_t header = little_endian(raw_.data() + p, 3);
      const bool last = header & 1;
      const unsigned type = (header >> 1) & 3;
      const std::size_t size = type == 1 ? 1 : header >> 3;  // an RLE block holds one byte
      if (type == 3) return damaged(p, "a block of the reserved type");
      if (raw_.size() - p - 3 < size) return false;
      const std::size_t end = p + 3 + size + (last && checksum ? 4 : 0);
      if (end > raw_.size() || !feed(p, end, text)) return false;
      p = end;
      if (ends_a_line(text)) clean = {text.size(), p};
      if (last) break;
    }
    pos = p;
    return true;
  }

  // Decode raw_[from, to), appending what comes out to @p text.
  bool feed(std::size_t from, std::size_t to, std::string& text) {
    ZSTD_inBuffer in{raw_.data() + from, to - from, 0};
    for (;;) {
      const std::size_t at = text.size();
      text.resize(at + kChunk);
      ZSTD_outBuffer out{text.data() + at, kChunk, 0};
      const std::size_t rc = ZSTD_decompressStream(ds_, &out, &in);
      text.resize(at + out.pos);
      if (ZSTD_isError(rc)) return damaged(from + in.pos, ZSTD_getErrorName(rc));
      if (in.pos == in.size && out.pos < kChunk) return true;
    }
  }

  static constexpr std::size_t kChunk = 1 << 17;
  const std::string& raw_;
  ZSTD_DStream* ds_;
  std::string damage_;
};

DecodedText decode_zstd(const std::string& raw) { return ZstdReader(raw).read(); }

}  // namespace

DecodedText decode_text(const std::string& raw, Compression c) {
  if (c == Compression::gzip) return decode_gzip(raw);
  if (c == Compression::zstd) return decode_zstd(raw);
  // Plain text: a last line without its newline is torn.
  DecodedText d;
  const auto last = raw.rfind('\n');
  d.kept_bytes = last == std::string::npos ? 0 : last + 1;
  d.text = raw.substr(0, d.kept_bytes);
  d.torn_bytes = raw.size() - d.kept_bytes;
  return d;
}

}  // namespace arcmas
