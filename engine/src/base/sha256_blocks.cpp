#include "base/sha256_blocks.hpp"

#include "arcmas/toolkit/request_hash.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#include <immintrin.h>
#define ARCMAS_SHA_X86 1
#endif

namespace arcmas {

#ifdef ARCMAS_SHA_X86
namespace {

bool cpu_has_sha() {
  unsigned a, b, c, d;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
  const bool ssse3 = c & (1u << 9), sse41 = c & (1u << 19);
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return false;
  return ssse3 && sse41 && (b & (1u << 29));  // CPUID.7.0:EBX.SHA
}

// The SHA instructions keep the eight working variables in two registers,
// {A, B, E, F} and {C, D, G, H} (highest lane first), and do two rounds per
// sha256rnds2 with the message words plus round constants in the low half
// of its third operand. The message schedule runs four words at a time:
// sha256msg1 adds sigma0 of the next words, sha256msg2 adds sigma1 of the
// last ones.
__attribute__((target("sha,sse4.1,ssse3"))) void compress_with_sha(std::array<std::uint32_t, 8>& h,
                                                                   const unsigned char* data, std::size_t blocks) {
  const auto& k = llm_request::detail::kSha256Round;
  // Big-endian words from the bytes: reverse each group of four.
  const __m128i byte_swap = _mm_set_epi64x(0x0c0d0e0f08090a0bLL, 0x0405060700010203LL);

  // h = {a b c d}{e f g h}, lane 0 first, into {a b e f} and {c d g h}, highest lane first.
  const __m128i abcd = _mm_loadu_si128(reinterpret_cast<const __m128i*>(h.data()));
  const __m128i efgh = _mm_loadu_si128(reinterpret_cast<const __m128i*>(h.data() + 4));
  const __m128i badc = _mm_shuffle_epi32(abcd, 0xB1);  // lanes b a d c
  const __m128i hgfe = _mm_shuffle_epi32(efgh, 0x1B);  // lanes h g f e
  __m128i abef = _mm_alignr_epi8(badc, hgfe, 8);       // lanes f e b a
  __m128i cdgh = _mm_blend_epi16(hgfe, badc, 0xF0);    // lanes h g d c

  for (std::size_t n = 0; n < blocks; ++n, data += 64) {
    const __m128i abef_in = abef, cdgh_in = cdgh;
    __m128i w[4];  // the schedule's last sixteen words, four to a register
    for (int i = 0; i < 4; ++i)
      w[i] = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 16 * i)), byte_swap);
    for (int g = 0; g < 16; ++g) {  // rounds 4g .. 4g + 3
      __m128i& cur = w[g % 4];
      if (g >= 4) {
        // W[t] = sigma1(W[t-2]) + W[t-7] + sigma0(W[t-15]) + W[t-16], for t = 4g .. 4g + 3.
        const __m128i& prev = w[(g + 3) % 4];                         // W[4g-4 .. 4g-1]
        const __m128i t7 = _mm_alignr_epi8(prev, w[(g + 2) % 4], 4);  // W[4g-7 .. 4g-4]
        cur = _mm_sha256msg2_epu32(_mm_add_epi32(_mm_sha256msg1_epu32(cur, w[(g + 1) % 4]), t7), prev);
      }
      const __m128i wk = _mm_add_epi32(cur, _mm_loadu_si128(reinterpret_cast<const __m128i*>(k.data() + 4 * g)));
      // Two rounds, with the low two words: the register that held
      // {c d g h} receives the new {a b e f}, and the old {a b e f} is the
      // new {c d g h}. Two more with the high words swap them back.
      cdgh = _mm_sha256rnds2_epu32(cdgh, abef, wk);
      abef = _mm_sha256rnds2_epu32(abef, cdgh, _mm_shuffle_epi32(wk, 0x0E));
    }
    abef = _mm_add_epi32(abef, abef_in);
    cdgh = _mm_add_epi32(cdgh, cdgh_in);
  }

  // Back to {a b c d}{e f g h}.
  const __m128i feba = _mm_shuffle_epi32(abef, 0x1B);  // lanes a b e f
  const __m128i dchg = _mm_shuffle_epi32(cdgh, 0xB1);  // lanes g h c d
  _mm_storeu_si128(reinterpret_cast<__m128i*>(h.data()), _mm_blend_epi16(feba, dchg, 0xF0));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(h.data() + 4), _mm_alignr_epi8(dchg, feba, 8));
}

}  // namespace
#endif

bool sha256_has_cpu_instructions() {
#ifdef ARCMAS_SHA_X86
  static const bool has = cpu_has_sha();
  return has;
#else
  return false;
#endif
}

void sha256_compress_blocks(std::array<std::uint32_t, 8>& h, const unsigned char* data, std::size_t blocks) {
#ifdef ARCMAS_SHA_X86
  if (sha256_has_cpu_instructions()) return compress_with_sha(h, data, blocks);
#endif
  llm_request::detail::compress_blocks(h, data, blocks);
}

}  // namespace arcmas
