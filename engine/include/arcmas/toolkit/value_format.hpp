/**
 * @file value_format.hpp
 * @brief A {fmt} format string read once and applied often: the texts
 *        {fmt} writes, with the common forms written without {fmt}'s
 *        parser.
 *
 * A prompt prints a few dozen values at every poll with format strings
 * such as "{:.2f}" or "{:+.3f}". Handing each to fmt::runtime() parses it
 * again at every value, which cost more than the formatting itself. A
 * ValueFormat looks at its string once: "{}" of an integer, a text or a
 * flag, and "{:.Nf}" or "{:+.Nf}" of a finite double are written directly
 * (std::to_chars in fixed notation gives {fmt}'s digits for these, rounding
 * included: tested against fmt::format over ties and random values); any
 * other string, and a NaN or an infinity, go through {fmt} as before.
 *
 * This header uses {fmt}: a plugin that includes it links fmt::fmt.
 */
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace arcmas::sdk {

class ValueFormat {
 public:
  /** "{}": each value as {fmt}'s plain `{}` writes it. */
  ValueFormat() { read(); }
  /** @p format: a whole {fmt} format string with one replacement field,
   *  e.g. "{:.2f}". Not checked here: format it once with fmt::format to
   *  check it suits the value's type. */
  explicit ValueFormat(std::string format) : text_(std::move(format)) { read(); }

  const std::string& text() const { return text_; }

  void append(std::string& out, double v) const {
    if (fixed_ >= 0 && std::isfinite(v)) {
      char buf[400];  // the largest double in fixed notation with 17 decimals fits
      const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, fixed_);
      if (r.ec == std::errc()) {
        if (plus_ && buf[0] != '-') out += '+';
        out.append(buf, static_cast<std::size_t>(r.ptr - buf));
        return;
      }
    }
    fmt::format_to(std::back_inserter(out), fmt::runtime(text_), v);
  }
  void append(std::string& out, std::int64_t v) const {
    if (plain_) {
      char buf[24];
      const auto r = std::to_chars(buf, buf + sizeof buf, v);
      out.append(buf, static_cast<std::size_t>(r.ptr - buf));
      return;
    }
    fmt::format_to(std::back_inserter(out), fmt::runtime(text_), v);
  }
  void append(std::string& out, const std::string& v) const {
    if (plain_) {
      out += v;
      return;
    }
    fmt::format_to(std::back_inserter(out), fmt::runtime(text_), v);
  }
  void append(std::string& out, bool v) const {
    if (plain_) {
      out += v ? "true" : "false";
      return;
    }
    fmt::format_to(std::back_inserter(out), fmt::runtime(text_), v);
  }

 private:
  void read() {
    plain_ = text_ == "{}";
    // "{:.Nf}" or "{:+.Nf}" with N of one or two digits, at most 17.
    std::string_view s = text_;
    if (s.size() < 6 || s.substr(0, 2) != "{:" || s.substr(s.size() - 2) != "f}") return;
    s = s.substr(2, s.size() - 4);
    bool plus = false;
    if (!s.empty() && s.front() == '+') {
      plus = true;
      s.remove_prefix(1);
    }
    if (s.size() < 2 || s.size() > 3 || s.front() != '.') return;
    s.remove_prefix(1);
    int n = 0;
    for (char c : s) {
      if (c < '0' || c > '9') return;
      n = n * 10 + (c - '0');
    }
    if (s.size() == 2 && s.front() == '0') return;  // ".05f": let {fmt} read it
    if (n > 17) return;
    fixed_ = n;
    plus_ = plus;
  }

  std::string text_{"{}"};
  bool plain_{false};
  int fixed_{-1};  // N of "{:.Nf}", -1 for any other form
  bool plus_{false};
};

}  // namespace arcmas::sdk
