// File and text hashes for the manifest (the SDK holds the SHA-256 itself).
#include "base/sha256.hpp"

#include <fstream>
#include <sstream>

#include "arcmas/toolkit/request_hash.hpp"
#include "base/errors.hpp"
#include "base/sha256_blocks.hpp"

namespace arcmas {

std::string sha256_hex(std::string_view data) { return llm_request::sha256_hex_with(data, sha256_compress_blocks); }

std::string sha256_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RunError(path.string() + ": cannot read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return sha256_hex(ss.str());
}

}  // namespace arcmas
