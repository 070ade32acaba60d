// SHA-256 of a file or a string, hex-encoded (for the manifest's hashes),
// and a running hash of bytes given piece by piece (a writer hashes its file
// as it writes it, so the manifest need not read it back).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace arcmas {

std::string sha256_hex(std::string_view data);
/** Throws RunError if the file cannot be read. */
std::string sha256_file(const std::filesystem::path& path);

/** A file's size and SHA-256 (hex), as the manifest records them. */
struct FileHash {
  std::uint64_t bytes{0};
  std::string sha256;
};

/** SHA-256 of the concatenation of every piece given to update(), equal to
 *  sha256_hex of the whole. */
class Sha256 {
 public:
  Sha256();
  void update(const char* data, std::size_t n);
  void update(std::string_view data) { update(data.data(), data.size()); }
  /** Bytes given so far. */
  std::uint64_t size() const { return bytes_; }
  /** The hash of what was given so far (the running state is left as it is). */
  std::string hex() const;

 private:
  std::array<std::uint32_t, 8> h_;  // the state after the full blocks so far
  unsigned char pending_[64]{};     // a block's first bytes, not yet compressed
  std::size_t pending_size_{0};
  std::uint64_t bytes_{0};
};

}  // namespace arcmas
