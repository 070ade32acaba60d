// gzip: one member per file, flushed at each block (Z_SYNC_FLUSH), read
// member by member; inflate's block boundaries are where a torn file's
// readable part may end.
#include "codec/codec.hpp"

#include <zlib.h>

#include <stdexcept>

namespace arcmas {

namespace {

constexpr int kGzipWindowBits = 15 + 16;        // a gzip wrapper, not zlib's
constexpr int kAutoDetectWindowBits = 15 + 32;  // inflate: gzip or zlib

class GzipEncoder final : public BlockEncoder {
 public:
  explicit GzipEncoder(int level) {
    if (deflateInit2(&z_, level, Z_DEFLATED, kGzipWindowBits, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw std::runtime_error("gzip: cannot initialise the compressor");
  }
  ~GzipEncoder() override { deflateEnd(&z_); }
  GzipEncoder(const GzipEncoder&) = delete;
  GzipEncoder& operator=(const GzipEncoder&) = delete;

  void encode(const char* data, std::size_t n, bool end, std::string& out) override {
    out.clear();
    std::size_t room = n / 2 + 4096;
    z_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
    z_.avail_in = static_cast<uInt>(n);
    for (;;) {
      const std::size_t at = out.size();
      out.resize(at + room);
      z_.next_out = reinterpret_cast<Bytef*>(out.data() + at);
      z_.avail_out = static_cast<uInt>(room);
      const int rc = deflate(&z_, end ? Z_FINISH : Z_SYNC_FLUSH);
      out.resize(at + room - z_.avail_out);
      if (rc == Z_STREAM_ERROR) throw std::runtime_error("gzip: the compressor failed");
      // Done when all input is taken and the output buffer was not filled.
      if (end ? rc == Z_STREAM_END : (z_.avail_in == 0 && z_.avail_out > 0)) break;
      room *= 2;
    }
    if (end && deflateReset(&z_) != Z_OK) throw std::runtime_error("gzip: cannot reset the compressor");
  }

 private:
  z_stream z_{};
};

DecodedText decode_gzip(const std::string& raw) {
  DecodedText d;
  z_stream z{};
  if (inflateInit2(&z, kAutoDetectWindowBits) != Z_OK) throw std::runtime_error("gzip: cannot initialise");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  z.avail_in = static_cast<uInt>(raw.size());
  CleanPoint clean;
  char buf[1 << 16];
  bool at_end = false;  // the last member read ended, and nothing follows
  while (z.avail_in > 0) {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    const int rc = inflate(&z, Z_BLOCK);  // returns at each block boundary
    d.text.append(buf, sizeof buf - z.avail_out);
    const std::uint64_t at = raw.size() - z.avail_in;
    at_end = rc == Z_STREAM_END;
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
  d.ended = at_end && d.torn_bytes == 0 && d.damage.empty();
  return d;
}

class GzipCodec final : public Codec {
 public:
  Compression id() const override { return Compression::gzip; }
  const char* name() const override { return "gzip"; }
  const char* suffix() const override { return ".gz"; }
  int min_level() const override { return 1; }
  int max_level() const override { return 9; }
  std::unique_ptr<BlockEncoder> encoder(int level) const override { return std::make_unique<GzipEncoder>(level); }
  DecodedText decode(const std::string& raw) const override { return decode_gzip(raw); }
};

}  // namespace

const Codec& gzip_codec() {
  static const GzipCodec codec;
  return codec;
}

}  // namespace arcmas
