// The common answer read without a JSON tree or a schema validator: a flat
// object that the built-in answer schema (schemas/operator_output.schema.json)
// certainly accepts. Anything else (escapes, non-ASCII text, a fraction in
// the intensity, an unknown or repeated key, a value out of its range, a
// fenced answer) is left to the full parse and validation, which also word
// what is wrong; so an answer read here is one the full path would have
// read to the same values, and every other answer goes the way it went.
#pragma once

#include <charconv>
#include <cstdint>
#include <optional>
#include <string_view>
#include <system_error>

namespace arcmas::plugins::llm_answer {

struct PlainAnswer {
  std::string_view mode;       // IDLE, ACTIVE or SATURATED
  int intensity{0};            // 0..100
  std::string_view rationale;  // printable ASCII without escapes, at most 200 bytes
  std::optional<double> u_target;
};

namespace detail {

class FlatReader {
 public:
  explicit FlatReader(std::string_view s) : p_(s.data()), end_(s.data() + s.size()) {}

  std::optional<PlainAnswer> read(bool with_target) {
    PlainAnswer a;
    bool mode = false, intensity = false, rationale = false;
    blanks();
    if (!take('{')) return std::nullopt;
    for (bool first = true;; first = false) {
      blanks();
      if (first && take('}')) break;  // {}: the required keys are missing
      std::string_view key;
      if (!plain_string(key)) return std::nullopt;
      blanks();
      if (!take(':')) return std::nullopt;
      blanks();
      if (key == "mode" && !mode) {
        if (!plain_string(a.mode) || !(a.mode == "IDLE" || a.mode == "ACTIVE" || a.mode == "SATURATED"))
          return std::nullopt;
        mode = true;
      } else if (key == "intensity" && !intensity) {
        if (!whole_percent(a.intensity)) return std::nullopt;
        intensity = true;
      } else if (key == "rationale" && !rationale) {
        if (!plain_string(a.rationale) || a.rationale.size() > 200) return std::nullopt;
        rationale = true;
      } else if (key == "u_target" && with_target && !a.u_target) {
        double v = 0;
        if (!number(v)) return std::nullopt;
        a.u_target = v;
      } else {
        return std::nullopt;
      }
      blanks();
      if (take('}')) break;
      if (!take(',')) return std::nullopt;
    }
    blanks();
    if (p_ != end_ || !mode || !intensity || !rationale) return std::nullopt;
    return a;
  }

 private:
  void blanks() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
  }
  bool take(char c) {
    if (p_ == end_ || *p_ != c) return false;
    ++p_;
    return true;
  }
  /** A string of printable ASCII without escapes. */
  bool plain_string(std::string_view& out) {
    if (!take('"')) return false;
    const char* begin = p_;
    while (p_ != end_ && *p_ != '"') {
      const auto c = static_cast<unsigned char>(*p_);
      if (c < 0x20 || c >= 0x7F || c == '\\') return false;
      ++p_;
    }
    if (p_ == end_) return false;
    out = std::string_view(begin, static_cast<std::size_t>(p_ - begin));
    ++p_;
    return true;
  }
  /** 0..100 written as JSON writes an integer (no sign, no leading zero). */
  bool whole_percent(int& out) {
    const char* begin = p_;
    while (p_ != end_ && *p_ >= '0' && *p_ <= '9') ++p_;
    const std::size_t n = static_cast<std::size_t>(p_ - begin);
    if (n == 0 || n > 3 || (n > 1 && *begin == '0')) return false;
    if (p_ != end_ && (*p_ == '.' || *p_ == 'e' || *p_ == 'E')) return false;
    int v = 0;
    for (const char* q = begin; q != p_; ++q) v = v * 10 + (*q - '0');
    if (v > 100) return false;
    out = v;
    return true;
  }
  /** A JSON number of at most 24 characters, as a double. */
  bool number(double& out) {
    const char* begin = p_;
    if (p_ != end_ && *p_ == '-') ++p_;
    const char* digits = p_;
    while (p_ != end_ && ((*p_ >= '0' && *p_ <= '9') || *p_ == '.' || *p_ == 'e' || *p_ == 'E' || *p_ == '+' ||
                          *p_ == '-'))
      ++p_;
    const std::size_t n = static_cast<std::size_t>(p_ - begin);
    // JSON's own form: a digit first, no leading zero before another digit,
    // a digit after the point.
    if (n == 0 || n > 24 || digits == p_ || *digits < '0' || *digits > '9') return false;
    if (*digits == '0' && digits + 1 != p_ && digits[1] >= '0' && digits[1] <= '9') return false;
    for (const char* q = digits; q + 1 < p_; ++q)
      if (*q == '.' && !(q[1] >= '0' && q[1] <= '9')) return false;
    if (p_[-1] == '.' || p_[-1] == 'e' || p_[-1] == 'E' || p_[-1] == '+' || p_[-1] == '-') return false;
    const auto r = std::from_chars(begin, p_, out);
    if (r.ec != std::errc() || r.ptr != p_) return false;
    // A JSON integer is read as one: "-0" is 0, not -0.0.
    if (out == 0.0 && std::string_view(digits, static_cast<std::size_t>(p_ - digits)).find_first_of(".eE") ==
                          std::string_view::npos)
      out = 0.0;
    return true;
  }

  const char* p_;
  const char* end_;
};

}  // namespace detail

/** @p text read as the built-in schema's answer, if it is of the plain
 *  kind described above; @p with_target: u_target may appear. */
inline std::optional<PlainAnswer> read_plain_answer(std::string_view text, bool with_target) {
  // A plain answer is short: a longer text (blanks past the parser's bound
  // among them) goes the full way.
  if (text.size() > 64 * 1024) return std::nullopt;
  return detail::FlatReader(text).read(with_target);
}

}  // namespace arcmas::plugins::llm_answer
