#include "codec/compression.hpp"

#include <zlib.h>
#include <zstd.h>

#include <stdexcept>

namespace arcmas {

namespace {
// The fastest levels: at gzip level 6 the benchmark run (see the README) was
// about 6 times slower per sample, for trajectory files only 10 % smaller.
constexpr int kGzipLevel = 1;
constexpr int kZstdLevel = 1;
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

struct MemberEncoder::State {
  z_stream gz{};
  bool gz_ready{false};
  ZSTD_CCtx* zc{nullptr};
  ~State() {
    if (gz_ready) deflateEnd(&gz);
    if (zc) ZSTD_freeCCtx(zc);
  }
};

MemberEncoder::MemberEncoder(Compression c) : kind_(c), state_(std::make_unique<State>()) {
  if (c == Compression::gzip) {
    if (deflateInit2(&state_->gz, kGzipLevel, Z_DEFLATED, kGzipWindowBits, 8, Z_DEFAULT_STRATEGY) != Z_OK)
      throw std::runtime_error("gzip: cannot initialise the compressor");
    state_->gz_ready = true;
  } else if (c == Compression::zstd) {
    state_->zc = ZSTD_createCCtx();
    if (!state_->zc) throw std::runtime_error("zstd: cannot initialise the compressor");
    ZSTD_CCtx_setParameter(state_->zc, ZSTD_c_compressionLevel, kZstdLevel);
    ZSTD_CCtx_setParameter(state_->zc, ZSTD_c_checksumFlag, 1);
  }
}

MemberEncoder::~MemberEncoder() = default;

void MemberEncoder::encode(const char* data, std::size_t n, std::string& out) {
  if (kind_ == Compression::none) {
    out.assign(data, n);
    return;
  }
  if (kind_ == Compression::zstd) {
    out.resize(ZSTD_compressBound(n));
    const std::size_t m = ZSTD_compress2(state_->zc, out.data(), out.size(), data, n);
    if (ZSTD_isError(m)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(m));
    out.resize(m);
    return;
  }
  z_stream& z = state_->gz;
  if (deflateReset(&z) != Z_OK) throw std::runtime_error("gzip: cannot reset the compressor");
  out.resize(deflateBound(&z, static_cast<uLong>(n)));
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  z.avail_in = static_cast<uInt>(n);
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  if (deflate(&z, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("gzip: the member did not fit its bound");
  out.resize(out.size() - z.avail_out);
}

namespace {

// A member whose text does not end in a newline cannot have been written
// by a writer of whole lines: it ends the readable part, as a torn one does.
DecodedText decode_gzip(const std::string& raw) {
  DecodedText d;
  z_stream z{};
  if (inflateInit2(&z, kAutoDetectWindowBits) != Z_OK) throw std::runtime_error("gzip: cannot initialise");
  std::size_t pos = 0;
  std::string member;
  char buf[1 << 16];
  while (pos < raw.size()) {
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data() + pos));
    z.avail_in = static_cast<uInt>(raw.size() - pos);
    member.clear();
    int rc = Z_OK;
    while (rc == Z_OK) {
      z.next_out = reinterpret_cast<Bytef*>(buf);
      z.avail_out = sizeof buf;
      rc = inflate(&z, Z_NO_FLUSH);
      member.append(buf, sizeof buf - z.avail_out);
      if (rc == Z_BUF_ERROR && z.avail_in == 0) break;  // the input ended inside the member
    }
    if (rc != Z_STREAM_END || member.empty() || member.back() != '\n') break;
    pos = raw.size() - z.avail_in;
    d.text += member;
    d.kept_bytes = pos;
    inflateReset(&z);
  }
  inflateEnd(&z);
  d.torn_bytes = raw.size() - d.kept_bytes;
  return d;
}

DecodedText decode_zstd(const std::string& raw) {
  DecodedText d;
  std::size_t pos = 0;
  while (pos < raw.size()) {
    const char* frame = raw.data() + pos;
    const std::size_t left = raw.size() - pos;
    const std::size_t frame_size = ZSTD_findFrameCompressedSize(frame, left);
    if (ZSTD_isError(frame_size)) break;
    const unsigned long long content = ZSTD_getFrameContentSize(frame, frame_size);
    if (content == ZSTD_CONTENTSIZE_ERROR || content == ZSTD_CONTENTSIZE_UNKNOWN) break;
    const std::size_t at = d.text.size();
    d.text.resize(at + content);
    const std::size_t got = ZSTD_decompress(d.text.data() + at, content, frame, frame_size);
    if (ZSTD_isError(got) || got != content || content == 0 || d.text.back() != '\n') {
      d.text.resize(at);
      break;
    }
    pos += frame_size;
    d.kept_bytes = pos;
  }
  d.torn_bytes = raw.size() - d.kept_bytes;
  return d;
}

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
