// SHA-256's 64-byte block function for the engine's file hashes: the x86
// SHA extensions where the CPU has them (several times faster than the
// portable loop on the plugin files every run hashes), else the SDK's
// portable loop. Both give the same state; tests/test_sha256.cpp checks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace arcmas {

/** @p blocks consecutive 64-byte blocks of @p data into the state @p h. */
void sha256_compress_blocks(std::array<std::uint32_t, 8>& h, const unsigned char* data, std::size_t blocks);

/** Whether sha256_compress_blocks uses the CPU's SHA instructions. */
bool sha256_has_cpu_instructions();

}  // namespace arcmas
