// SHA-256 of a file or a string, hex-encoded (for the manifest's hashes).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace arcmas {

std::string sha256_hex(std::string_view data);
/** Throws RunError if the file cannot be read. */
std::string sha256_file(const std::filesystem::path& path);

}  // namespace arcmas
