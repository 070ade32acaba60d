/**
 * @file canonical_json.hpp
 * @brief Whether a text is already canonical JSON, checked in one pass and
 *        without building a tree.
 *
 * A text is canonical when nlohmann::json's dump() of its parse (with the
 * limits of bounded_json.hpp) gives it back byte for byte: no white space
 * outside strings, object keys in strictly increasing byte order, strings
 * escaped as dump() escapes them (only '"', '\\' and control characters,
 * in their short forms where JSON has one and as lower-case \u00xx
 * otherwise; valid UTF-8 raw), integers without a sign on zero or leading
 * zeros, and every other number in the digits dump() writes for the double
 * it reads as. An LLM request of several kilobytes is hashed, recorded and
 * sent as its canonical text; a caller that writes it canonically already
 * (the project's agents do) saves the host a parse and a dump per call.
 *
 * The check is conservative: a text it accepts is valid JSON within the
 * bounds and canonical; a text it refuses may still be both (an escaped
 * key, an integer of 19 digits or more), and the caller then parses it.
 */
#pragma once

#include <charconv>
#include <cstddef>
#include <cstring>
#include <string_view>
#include <system_error>
#include <vector>

#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/dumped_json.hpp"

namespace arcmas::sdk {

/** A top-level member of a canonical object: its key (the text between its
 *  quotes, which has no escapes) and its value's text. */
struct JsonMember {
  std::string_view key;
  std::string_view value;
};

namespace detail {

class CanonicalScan {
 public:
  /** With @p real_digits false, a real number is only checked to be a JSON
   *  number, not to be the digits dump() writes for it. */
  explicit CanonicalScan(std::string_view text, bool real_digits = true)
      : p_(text.data()), end_(text.data() + text.size()), real_digits_(real_digits) {}

  bool document(std::vector<JsonMember>* members) {
    if (static_cast<std::size_t>(end_ - p_) > kMaxJsonBytes) return false;
    members_ = members;
    return value(0) && p_ == end_;
  }

  /** The length of the canonical value the text starts with, 0 if none. */
  std::size_t prefix(std::vector<JsonMember>* members) {
    members_ = members;
    const char* begin = p_;
    if (static_cast<std::size_t>(end_ - p_) > kMaxJsonBytes) end_ = p_ + kMaxJsonBytes;
    return value(0) ? static_cast<std::size_t>(p_ - begin) : 0;
  }

 private:
  bool value(std::size_t depth) {
    if (p_ == end_ || ++values_ > kMaxJsonValues) return false;
    switch (*p_) {
      case '{': return object(depth + 1);
      case '[': return array(depth + 1);
      case '"': return string(nullptr);
      case 't': return literal("true");
      case 'f': return literal("false");
      case 'n': return literal("null");
      default: return number();
    }
  }

  bool object(std::size_t depth) {
    if (depth > kMaxJsonDepth) return false;
    std::vector<JsonMember>* members = depth == 1 ? members_ : nullptr;
    ++p_;
    if (p_ != end_ && *p_ == '}') return ++p_, true;
    std::string_view previous;
    for (bool first = true;; first = false) {
      std::string_view key;
      if (p_ == end_ || *p_ != '"' || !string(&key)) return false;
      if (!first && !key_less(previous, key)) return false;  // dump() writes keys sorted, once each
      previous = key;
      if (p_ == end_ || *p_ != ':') return false;
      const char* at = ++p_;
      if (!value(depth)) return false;
      if (members) members->push_back({key, std::string_view(at, static_cast<std::size_t>(p_ - at))});
      if (p_ == end_) return false;
      if (*p_ == '}') return ++p_, true;
      if (*p_++ != ',') return false;
    }
  }

  /** a < b in byte order, as std::string_view compares: keys are short and
   *  differ early, so a loop here beats a call to memcmp. */
  static bool key_less(std::string_view a, std::string_view b) {
    const std::size_t n = a.size() < b.size() ? a.size() : b.size();
    for (std::size_t i = 0; i < n; ++i)
      if (a[i] != b[i]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[i]);
    return a.size() < b.size();
  }

  bool array(std::size_t depth) {
    if (depth > kMaxJsonDepth) return false;
    ++p_;
    if (p_ != end_ && *p_ == ']') return ++p_, true;
    for (;;) {
      if (!value(depth) || p_ == end_) return false;
      if (*p_ == ']') return ++p_, true;
      if (*p_++ != ',') return false;
    }
  }

  bool literal(std::string_view word) {
    if (static_cast<std::size_t>(end_ - p_) < word.size() || std::memcmp(p_, word.data(), word.size()) != 0)
      return false;
    p_ += word.size();
    return true;
  }

  /** A quoted string; @p key, when given, gets its text and must have no
   *  escapes (a key is compared by its bytes). */
  bool string(std::string_view* key) {
    const char* begin = ++p_;
    for (;;) {
      // Plain ASCII in runs (SSE2 where there is), up to the next byte that
      // needs a look.
      p_ = end_of_plain_ascii(p_, end_);
      if (p_ == end_) return false;
      const auto c = static_cast<unsigned char>(*p_);
      if (c == '"') {
        if (key) *key = std::string_view(begin, static_cast<std::size_t>(p_ - begin));
        ++p_;
        return true;
      }
      if (c == '\\') {
        if (key || !escape()) return false;
      } else if (c < 0x20) {
        return false;
      } else if (!utf8()) {  // end_of_plain_ascii stops at nothing else
        return false;
      }
    }
  }

  /** An escape as dump() writes it. */
  bool escape() {
    if (end_ - p_ < 2) return false;
    switch (p_[1]) {
      case '"':
      case '\\':
      case 'b':
      case 'f':
      case 'n':
      case 'r':
      case 't': p_ += 2; return true;
      case 'u': break;
      default: return false;  // "\/" reads as '/', which dump() writes raw
    }
    if (end_ - p_ < 6 || p_[2] != '0' || p_[3] != '0') return false;
    const auto hex = [](char h) { return (h >= '0' && h <= '9') ? h - '0' : (h >= 'a' && h <= 'f') ? h - 'a' + 10 : -1; };
    const int hi = hex(p_[4]), lo = hex(p_[5]);
    if (hi < 0 || lo < 0) return false;
    const int code = hi * 16 + lo;
    // Only control characters without a short form are written this way.
    if (code >= 0x20 || code == 0x08 || code == 0x09 || code == 0x0A || code == 0x0C || code == 0x0D) return false;
    p_ += 6;
    return true;
  }

  /** One UTF-8 sequence, well formed as the parser requires (RFC 3629). */
  bool utf8() {
    const auto at = [&](std::ptrdiff_t i) { return static_cast<unsigned char>(p_[i]); };
    const auto in = [](unsigned char b, unsigned lo, unsigned hi) { return b >= lo && b <= hi; };
    const unsigned char c = at(0);
    const std::ptrdiff_t left = end_ - p_;
    std::ptrdiff_t n = 0;
    unsigned lo = 0x80, hi = 0xBF;  // the range of the second byte
    if (in(c, 0xC2, 0xDF)) n = 2;
    else if (c == 0xE0) n = 3, lo = 0xA0;
    else if (in(c, 0xE1, 0xEC) || in(c, 0xEE, 0xEF)) n = 3;
    else if (c == 0xED) n = 3, hi = 0x9F;
    else if (c == 0xF0) n = 4, lo = 0x90;
    else if (in(c, 0xF1, 0xF3)) n = 4;
    else if (c == 0xF4) n = 4, hi = 0x8F;
    else return false;
    if (left < n || !in(at(1), lo, hi)) return false;
    for (std::ptrdiff_t i = 2; i < n; ++i)
      if (!in(at(i), 0x80, 0xBF)) return false;
    p_ += n;
    return true;
  }

  bool number() {
    const char* begin = p_;
    if (p_ != end_ && *p_ == '-') ++p_;
    const char* digits = p_;
    if (p_ == end_ || *p_ < '0' || *p_ > '9') return false;
    if (*p_ == '0') {
      ++p_;
    } else {
      while (p_ != end_ && *p_ >= '0' && *p_ <= '9') ++p_;
    }
    const std::size_t whole_digits = static_cast<std::size_t>(p_ - digits);
    bool real = false;
    bool point_zero = false;  // the fraction is ".0"
    bool exponent = false;
    if (p_ != end_ && *p_ == '.') {
      real = true;
      ++p_;
      const char* f = p_;
      while (p_ != end_ && *p_ >= '0' && *p_ <= '9') ++p_;
      if (p_ == f) return false;
      point_zero = p_ - f == 1 && *f == '0';
    }
    if (p_ != end_ && (*p_ == 'e' || *p_ == 'E')) {
      real = exponent = true;
      ++p_;
      if (p_ != end_ && (*p_ == '+' || *p_ == '-')) ++p_;
      const char* e = p_;
      while (p_ != end_ && *p_ >= '0' && *p_ <= '9') ++p_;
      if (p_ == e) return false;
    }
    const std::string_view text(begin, static_cast<std::size_t>(p_ - begin));
    if (!real) {
      // An integer: dump() writes it back unless it is "-0" or too long to
      // be sure it fits the integer types (then the caller parses).
      const std::size_t n = static_cast<std::size_t>(p_ - digits);
      return n <= 18 && !(n == 1 && *digits == '0' && begin != digits);
    }
    // A whole number of at most 15 digits and ".0" is how dump() writes
    // that number (exact in a double; append_dumped_number's rule): no
    // need to read it and write it back.
    if (!real_digits_ || (point_zero && !exponent && whole_digits <= 15)) return true;
    double v = 0;
    const auto [end, ec] = std::from_chars(begin, p_, v);
    if (ec != std::errc() || end != p_) return false;
    char buf[64];
    const char* out = nlohmann::detail::to_chars(buf, buf + sizeof buf, v);
    return text == std::string_view(buf, static_cast<std::size_t>(out - buf));
  }

  const char* p_;
  const char* end_;
  bool real_digits_{true};
  std::size_t values_{0};
  std::vector<JsonMember>* members_{nullptr};
};

}  // namespace detail

/** True if @p text is canonical JSON (see the file's comment). When it is
 *  and is an object, @p members (if given) gets its top-level members in
 *  order; otherwise @p members may hold some of them. */
inline bool is_canonical_json(std::string_view text, std::vector<JsonMember>* members = nullptr) {
  if (members) members->clear();
  return detail::CanonicalScan(text).document(members);
}

/** The length of the canonical JSON value @p text starts with (whatever
 *  follows it), or 0 when it starts with none; of an object, @p members
 *  (if given) gets its top-level members. For a reader that needs one
 *  member at the front of a large text whose writer is trusted for the rest. */
inline std::size_t canonical_json_prefix(std::string_view text, std::vector<JsonMember>* members = nullptr) {
  if (members) members->clear();
  return detail::CanonicalScan(text).prefix(members);
}

/** As canonical_json_prefix(), but the digits of a real number are not
 *  checked against what dump() writes (only that it is a JSON number):
 *  for a reader that wants the members and their values, which the digits
 *  give whatever their form, and not the canonical text (to hash it, say).
 *  Integers are held to the canonical rule still (no "-0", which reads as
 *  a different double than it parses to). */
inline std::size_t canonical_json_prefix_any_reals(std::string_view text, std::vector<JsonMember>* members = nullptr) {
  if (members) members->clear();
  return detail::CanonicalScan(text, false).prefix(members);
}

}  // namespace arcmas::sdk
