/**
 * @file dumped_json.hpp
 * @brief Text exactly as nlohmann::json's dump() writes it, for plugins that
 *        write a record by hand and must not change its bytes.
 *
 * Kept apart from json_text.hpp (plain shortest-digit numbers, no JSON
 * library) so that a plugin which needs only those does not compile the
 * library's serialiser in.
 */
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <nlohmann/json.hpp>

namespace arcmas::sdk {

/** @p v as nlohmann::json's dump() writes a double: the same digits, "0.0"
 *  for zero and a ".0" after a whole number, null for NaN and infinities.
 *  A record written by hand with it can equal record().dump() byte for
 *  byte, so a plugin's log does not change when it stops building JSON. */
inline void append_dumped_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  if (v == 0) {
    out += std::signbit(v) ? "-0.0" : "0.0";
    return;
  }
  // A whole number below 1e15 is exact in a double, and dump() writes it as
  // its integer digits and ".0" (dump() turns to exponents at 16 digits):
  // written so here without the shortest-digits search.
  if (std::fabs(v) < 1e15 && v == std::trunc(v)) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(v));
    out.append(buf, static_cast<std::size_t>(r.ptr - buf));
    out += ".0";
    return;
  }
  char buf[64];
  const char* end = nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(end - buf));
}

/** The first byte from @p p on (before @p end) that a JSON string cannot
 *  carry as it is in plain ASCII: a quote, a backslash, a control character
 *  or a byte of 0x80 and above (part of a UTF-8 sequence); @p end if none.
 *  Sixteen bytes at a time where the CPU has SSE2 (every x86-64 does). */
inline const char* end_of_plain_ascii(const char* p, const char* end) {
#if defined(__SSE2__)
  while (end - p >= 16) {
    const __m128i w = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    // A signed compare: bytes of 0x80 and above are negative, so below 0x20 too.
    const __m128i special = _mm_or_si128(
        _mm_or_si128(_mm_cmpeq_epi8(w, _mm_set1_epi8('"')), _mm_cmpeq_epi8(w, _mm_set1_epi8('\\'))),
        _mm_cmplt_epi8(w, _mm_set1_epi8(0x20)));
    if (const int mask = _mm_movemask_epi8(special)) return p + __builtin_ctz(static_cast<unsigned>(mask));
    p += 16;
  }
#endif
  for (; p != end; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (c == '"' || c == '\\' || c < 0x20 || c >= 0x80) return p;
  }
  return end;
}

/** Append @p s as a JSON string, quoted and escaped as dump() writes it.
 *  ASCII is written here, a run of plain bytes at a time (dump() decodes
 *  UTF-8 at every byte, the larger share of a long prompt's cost); a text
 *  with any other byte goes through dump() itself, which throws
 *  nlohmann::json::type_error on invalid UTF-8. */
inline void append_quoted_json(std::string& out, std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  const std::size_t start = out.size();
  out.reserve(out.size() + s.size() + 2);
  out += '"';
  const char* p = s.data();
  const char* const end = s.data() + s.size();
  while (true) {
    const char* q = end_of_plain_ascii(p, end);
    out.append(p, static_cast<std::size_t>(q - p));
    if (q == end) break;
    const char c = *q;
    p = q + 1;
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) >= 0x80) {  // not ASCII: dump() writes the whole text
          out.resize(start);
          out += nlohmann::json(std::string(s)).dump();
          return;
        }
        out += "\\u00";
        out += kHex[(c >> 4) & 0xF];
        out += kHex[c & 0xF];
    }
  }
  out += '"';
}

/** @p s as a JSON string, quoted and escaped as dump() writes it (for text
 *  known once, such as element names: quote it once, append it often). */
inline std::string quoted_json(std::string_view s) {
  std::string out;
  append_quoted_json(out, s);
  return out;
}

}  // namespace arcmas::sdk
