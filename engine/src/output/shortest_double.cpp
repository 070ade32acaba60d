#include "output/shortest_double.hpp"

#include <cstdint>
#include <cstring>

#include <fmt/format.h>

namespace arcmas {

namespace {

constexpr char kPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

void write_pair(char* p, unsigned pair) { std::memcpy(p, kPairs + 2 * pair, 2); }

// The eight decimal digits of @p n < 10^8, zero-padded, at [p, p + 8).
void write_eight(char* p, std::uint32_t n) {
  const std::uint32_t hi = n / 10000, lo = n % 10000;
  write_pair(p, hi / 100);
  write_pair(p + 2, hi % 100);
  write_pair(p + 4, lo / 100);
  write_pair(p + 6, lo % 100);
}

// The decimal digits of @p n, right-aligned to end at @p end; returns their
// count. Eight digits at a time in 32-bit arithmetic, then pairs.
int write_digits_backwards(std::uint64_t n, char* end) {
  char* p = end;
  while (n >= 100000000) {
    p -= 8;
    write_eight(p, static_cast<std::uint32_t>(n % 100000000));
    n /= 100000000;
  }
  auto m = static_cast<std::uint32_t>(n);
  while (m >= 100) {
    p -= 2;
    write_pair(p, m % 100);
    m /= 100;
  }
  if (m >= 10) {
    p -= 2;
    write_pair(p, m);
  } else {
    *--p = static_cast<char>('0' + m);
  }
  return static_cast<int>(end - p);
}

}  // namespace

namespace {

constexpr std::uint64_t kPow10[] = {1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull,
                                    100000000ull, 1000000000ull, 10000000000ull, 100000000000ull,
                                    1000000000000ull, 10000000000000ull, 100000000000000ull,
                                    1000000000000000ull, 10000000000000000ull, 100000000000000000ull};

// The sign and the special values; false when @p v is finite (then @p
// magnitude is |v|).
bool write_sign_or_special(double v, char*& out, double& magnitude) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  if (bits >> 63) *out++ = '-';
  bits &= ~(std::uint64_t{1} << 63);
  constexpr std::uint64_t kExponentMask = std::uint64_t{0x7ff} << 52;
  if ((bits & kExponentMask) == kExponentMask) {
    std::memcpy(out, (bits & ~kExponentMask) ? "nan" : "inf", 3);
    out += 3;
    return true;
  }
  std::memcpy(&magnitude, &bits, sizeof bits);
  return false;
}

// significand x 10^exponent, laid out as fmt's "{}" lays out a double.
char* write_decimal(std::uint64_t significand, int exponent, char* out) {
  // Digits end half way through, so that a fixed-size copy of kCopy bytes
  // from any digit stays inside: fixed sizes copy without a call.
  constexpr std::size_t kCopy = 24;
  char digits[2 * kCopy];
  char* const digits_end = digits + kCopy;
  const int size = write_digits_backwards(significand, digits_end);
  const char* d = digits_end - size;
  const int output_exp = exponent + size - 1;

  if (output_exp < -4 || output_exp >= 16) {  // d[.ddd]e±XX
    *out++ = d[0];
    if (size > 1) {
      *out++ = '.';
      std::memcpy(out, d + 1, kCopy);
      out += size - 1;
    }
    *out++ = 'e';
    int e = output_exp;
    *out++ = e < 0 ? '-' : '+';
    if (e < 0) e = -e;
    if (e >= 100) {
      *out++ = static_cast<char>('0' + e / 100);
      e %= 100;
    }
    std::memcpy(out, kPairs + 2 * e, 2);
    return out + 2;
  }
  if (exponent >= 0) {  // ddd000
    std::memcpy(out, d, kCopy);
    out += size;
    std::memset(out, '0', static_cast<std::size_t>(exponent));
    return out + exponent;
  }
  const int integral = size + exponent;
  if (integral > 0) {  // dd.dd
    std::memcpy(out, d, kCopy);
    out += integral;
    *out++ = '.';
    std::memcpy(out, d + integral, kCopy);
    return out + (size - integral);
  }
  *out++ = '0';  // 0.000ddd
  *out++ = '.';
  std::memset(out, '0', static_cast<std::size_t>(-integral));
  out += -integral;
  std::memcpy(out, d, kCopy);
  return out + size;
}

int digit_count(std::uint64_t n) {
  int k = 1;
  while (k < 18 && n >= kPow10[k]) ++k;
  return k;
}

}  // namespace

char* write_shortest(double v, char* out) {
  double magnitude;
  if (write_sign_or_special(v, out, magnitude)) return out;
  // Below 2^53 doubles hold every integer, so an integer's shortest digits
  // are its own (times, counts, held commands): no digit search needed.
  constexpr double kExactIntegers = 9007199254740992.0;  // 2^53
  if (magnitude < kExactIntegers) {
    const auto n = static_cast<std::uint64_t>(magnitude);
    if (static_cast<double>(n) == magnitude) return write_decimal(n, 0, out);
  }
  const auto dec = fmt::detail::dragonbox::to_decimal(magnitude);
  return write_decimal(dec.significand, dec.exponent, out);
}

char* write_rounded(double v, int digits, char* out) {
  double magnitude;
  if (write_sign_or_special(v, out, magnitude)) return out;
  const auto dec = fmt::detail::dragonbox::to_decimal(magnitude);
  std::uint64_t significand = dec.significand;
  int exponent = dec.exponent;
  const int size = digit_count(significand);
  if (digits > 0 && size > digits) {
    const std::uint64_t unit = kPow10[size - digits];
    const std::uint64_t rest = significand % unit;
    significand /= unit;
    exponent += size - digits;
    if (rest >= unit - rest) ++significand;  // halves round away from zero
    if (significand == kPow10[digits]) {
      significand /= 10;
      ++exponent;
    }
    while (significand != 0 && significand % 10 == 0) {
      significand /= 10;
      ++exponent;
    }
  }
  return write_decimal(significand, exponent, out);
}

}  // namespace arcmas
