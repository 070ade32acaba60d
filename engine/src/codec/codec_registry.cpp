#include "codec/codec.hpp"

#include <stdexcept>

namespace arcmas {

const std::vector<const Codec*>& codecs() {
  static const std::vector<const Codec*> all = {&plain_codec(), &gzip_codec(), &zstd_codec()};
  return all;
}

const Codec& codec_of(Compression c) {
  for (const Codec* codec : codecs())
    if (codec->id() == c) return *codec;
  throw std::logic_error("no codec for compression " + std::to_string(static_cast<int>(c)));
}

}  // namespace arcmas
