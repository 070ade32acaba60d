// File and text hashes for the manifest (the SDK holds the SHA-256 itself).
#include "base/sha256.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "arcmas/toolkit/request_hash.hpp"
#include "base/errors.hpp"
#include "base/sha256_blocks.hpp"

namespace arcmas {

std::string sha256_hex(std::string_view data) { return llm_request::sha256_hex_with(data, sha256_compress_blocks); }

Sha256::Sha256() : h_(llm_request::detail::kSha256Initial) {}

void Sha256::update(const char* data, std::size_t n) {
  bytes_ += n;
  const auto* p = reinterpret_cast<const unsigned char*>(data);
  if (pending_size_ > 0) {
    const std::size_t take = std::min(n, sizeof pending_ - pending_size_);
    std::memcpy(pending_ + pending_size_, p, take);
    pending_size_ += take;
    p += take;
    n -= take;
    if (pending_size_ < sizeof pending_) return;
    sha256_compress_blocks(h_, pending_, 1);
    pending_size_ = 0;
  }
  const std::size_t blocks = n / 64;
  sha256_compress_blocks(h_, p, blocks);
  pending_size_ = n - 64 * blocks;
  std::memcpy(pending_, p + 64 * blocks, pending_size_);
}

std::string Sha256::hex() const {
  return llm_request::detail::finish_hex(h_, pending_, pending_size_, bytes_, sha256_compress_blocks);
}

// Read in pieces: a large file (a cassette of tens of MB) is never held
// whole in memory.
std::string sha256_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw RunError(path.string() + ": cannot read");
  std::vector<char> buffer(1 << 20);
  Sha256 hash;
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      throw RunError(path.string() + ": cannot read");
    }
    if (n == 0) break;
    hash.update(buffer.data(), static_cast<std::size_t>(n));
  }
  ::close(fd);
  return hash.hex();
}

}  // namespace arcmas
