// zstd: one frame per file, with its content checksum, flushed at each
// block (ZSTD_e_flush); the reader walks the frames and blocks of the format
// (RFC 8878) itself, to know where each block ends.
#include "codec/codec.hpp"

#include <zstd.h>

#include <algorithm>
#include <stdexcept>

namespace arcmas {

namespace {

class ZstdEncoder final : public BlockEncoder {
 public:
  explicit ZstdEncoder(int level) : zc_(ZSTD_createCCtx()) {
    if (!zc_) throw std::runtime_error("zstd: cannot initialise the compressor");
    ZSTD_CCtx_setParameter(zc_, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(zc_, ZSTD_c_checksumFlag, 1);
  }
  ~ZstdEncoder() override { ZSTD_freeCCtx(zc_); }
  ZstdEncoder(const ZstdEncoder&) = delete;
  ZstdEncoder& operator=(const ZstdEncoder&) = delete;

  void encode(const char* data, std::size_t n, bool end, std::string& out) override {
    out.clear();
    std::size_t room = n / 2 + 4096;
    ZSTD_inBuffer in{data, n, 0};
    for (;;) {
      const std::size_t at = out.size();
      out.resize(at + room);
      ZSTD_outBuffer o{out.data() + at, room, 0};
      const std::size_t left = ZSTD_compressStream2(zc_, &o, &in, end ? ZSTD_e_end : ZSTD_e_flush);
      if (ZSTD_isError(left)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(left));
      out.resize(at + o.pos);
      if (left == 0) return;
      room *= 2;
    }
  }

 private:
  ZSTD_CCtx* zc_;
};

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
    bool at_end = false;  // the last frame read ended, with its checksum
    while (pos < raw_.size() && (at_end = frame(pos, d.text, clean))) {
    }
    d.text.resize(clean.text);
    d.kept_bytes = clean.bytes;
    d.torn_bytes = raw_.size() - d.kept_bytes;
    d.ended = at_end && pos == raw_.size() && d.torn_bytes == 0 && damage_.empty();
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

class ZstdCodec final : public Codec {
 public:
  Compression id() const override { return Compression::zstd; }
  const char* name() const override { return "zstd"; }
  const char* suffix() const override { return ".zst"; }
  int min_level() const override { return 1; }
  int max_level() const override { return 19; }  // 20-22 need a window most readers refuse by default
  std::unique_ptr<BlockEncoder> encoder(int level) const override { return std::make_unique<ZstdEncoder>(level); }
  DecodedText decode(const std::string& raw) const override { return ZstdReader(raw).read(); }
};

}  // namespace

const Codec& zstd_codec() {
  static const ZstdCodec codec;
  return codec;
}

}  // namespace arcmas
