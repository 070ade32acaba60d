/**
 * @file request_hash.hpp
 * @brief The identity of an LLM request: SHA-256 of its canonical text.
 *
 * The canonical text is the request parsed as JSON, without the top-level
 * "timeout_s" (the host adds it from the wall-clock budget left, so it is not
 * part of what was asked), serialised compactly with object keys sorted (as
 * nlohmann::json always does). The host, the replay backend and the emulated
 * backend include this header, so a recorded request and a replayed one hash
 * alike. The engine's file hashes use the same SHA-256.
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "arcmas/toolkit/bounded_json.hpp"

namespace arcmas::llm_request {

namespace detail {

inline constexpr std::array<std::uint32_t, 64> kSha256Round = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

inline std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

inline void compress(std::array<std::uint32_t, 8>& h, const unsigned char* block) {
  std::uint32_t w[64];
  for (int i = 0; i < 16; ++i)
    w[i] = (std::uint32_t(block[4 * i]) << 24) | (std::uint32_t(block[4 * i + 1]) << 16) |
           (std::uint32_t(block[4 * i + 2]) << 8) | std::uint32_t(block[4 * i + 3]);
  for (int i = 16; i < 64; ++i) {
    const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
    const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  auto [a, b, c, d, e, f, g, hh] = h;
  for (int i = 0; i < 64; ++i) {
    const std::uint32_t S1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
    const std::uint32_t ch = (e & f) ^ (~e & g);
    const std::uint32_t t1 = hh + S1 + ch + kSha256Round[static_cast<std::size_t>(i)] + w[i];
    const std::uint32_t S0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
    const std::uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
    const std::uint32_t t2 = S0 + maj;
    hh = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  h[0] += a;
  h[1] += b;
  h[2] += c;
  h[3] += d;
  h[4] += e;
  h[5] += f;
  h[6] += g;
  h[7] += hh;
}

/** @p blocks consecutive 64-byte blocks from @p data into @p h. */
inline void compress_blocks(std::array<std::uint32_t, 8>& h, const unsigned char* data, std::size_t blocks) {
  for (std::size_t i = 0; i < blocks; ++i) compress(h, data + 64 * i);
}

/** The hash state before the first block. */
inline constexpr std::array<std::uint32_t, 8> kSha256Initial = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                                                0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};

/** The hash of a message of @p bytes bytes whose full blocks are in @p h
 *  and whose last @p rest (< 64) bytes are @p last, as 64 lower-case hex
 *  digits: FIPS 180-4 padding (0x80, zeros, the length in bits,
 *  big-endian) compressed with @p compress_blocks. */
template <class CompressBlocks>
std::string finish_hex(std::array<std::uint32_t, 8> h, const unsigned char* last, std::size_t rest,
                       std::uint64_t bytes, CompressBlocks&& compress_blocks) {
  unsigned char tail[128] = {};
  for (std::size_t i = 0; i < rest; ++i) tail[i] = last[i];
  tail[rest] = 0x80;
  const std::size_t tail_len = rest + 9 <= 64 ? 64 : 128;
  const std::uint64_t bits = bytes * 8;
  for (int i = 0; i < 8; ++i)
    tail[tail_len - 1 - static_cast<std::size_t>(i)] = static_cast<unsigned char>(bits >> (8 * i));
  compress_blocks(h, tail, tail_len / 64);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(64);
  for (std::uint32_t v : h)
    for (int s = 28; s >= 0; s -= 4) out += kHex[(v >> s) & 0xF];
  return out;
}

}  // namespace detail

/** FIPS 180-4 SHA-256 of @p data, as 64 lower-case hex digits, with
 *  @p compress_blocks (called as detail::compress_blocks is) doing the
 *  64-byte blocks: a caller may pass a faster one that agrees with it. */
template <class CompressBlocks>
std::string sha256_hex_with(std::string_view data, CompressBlocks&& compress_blocks) {
  std::array<std::uint32_t, 8> h = detail::kSha256Initial;
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t full = data.size() / 64;
  compress_blocks(h, bytes, full);
  return detail::finish_hex(h, bytes + 64 * full, data.size() - 64 * full, data.size(), compress_blocks);
}

/** FIPS 180-4 SHA-256 of @p data, as 64 lower-case hex digits. */
inline std::string sha256_hex(std::string_view data) { return sha256_hex_with(data, detail::compress_blocks); }

/** The canonical text of a parsed request (see the file comment). */
inline std::string canonical_request(nlohmann::json request) {
  if (request.is_object()) request.erase("timeout_s");
  // Invalid UTF-8 is replaced rather than thrown on, so every request hashes.
  return request.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

/** The canonical text of a request given as JSON text; throws
 *  nlohmann::json::parse_error when it is not JSON and sdk::JsonLimitError when
 *  it is nested too deep to write back (bounded_json.hpp). */
inline std::string canonical_request_text(std::string_view request_json) {
  return canonical_request(sdk::parse_bounded_json(request_json));
}

/** SHA-256 (hex) of the canonical request, from its JSON text. */
inline std::string request_hash(std::string_view request_json) {
  return sha256_hex(canonical_request_text(request_json));
}

/** SHA-256 (hex) of the canonical request, from the parsed document. (A
 *  separate name: a string argument would be ambiguous between the two.) */
inline std::string request_hash_of(const nlohmann::json& request) {
  return sha256_hex(canonical_request(request));
}

}  // namespace arcmas::llm_request
