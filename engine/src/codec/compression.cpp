#include "codec/compression.hpp"

#include <stdexcept>
#include <string>

#include "codec/codec.hpp"

namespace arcmas {

const char* compression_name(Compression c) { return codec_of(c).name(); }

std::optional<Compression> parse_compression(std::string_view name) {
  for (const Codec* c : codecs())
    if (name == c->name()) return c->id();
  return std::nullopt;
}

const char* compression_suffix(Compression c) { return codec_of(c).suffix(); }

Compression compression_of(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  for (const Codec* c : codecs())
    if (*c->suffix() != '\0' && ext == c->suffix()) return c->id();
  return Compression::none;
}

int min_compression_level(Compression c) { return codec_of(c).min_level(); }

int max_compression_level(Compression c) { return codec_of(c).max_level(); }

StreamEncoder::StreamEncoder(Compression c, int level) {
  const Codec& codec = codec_of(c);
  if (level == 0) level = kDefaultCompressionLevel;
  if (c != Compression::none && (level < codec.min_level() || level > codec.max_level()))
    throw std::invalid_argument(std::string(codec.name()) + ": no compression level " + std::to_string(level));
  encoder_ = codec.encoder(level);
}

StreamEncoder::~StreamEncoder() = default;

void StreamEncoder::encode(const char* data, std::size_t n, std::string& out) { encoder_->encode(data, n, false, out); }

void StreamEncoder::finish(std::string& out) { encoder_->encode(nullptr, 0, true, out); }

std::string compress_text(const std::string& text, Compression c, int level) {
  StreamEncoder enc(c, level);
  std::string out, tail;
  enc.encode(text.data(), text.size(), out);
  enc.finish(tail);
  return c == Compression::none ? text : out + tail;
}

DecodedText decode_text(const std::string& raw, Compression c) { return codec_of(c).decode(raw); }

}  // namespace arcmas
