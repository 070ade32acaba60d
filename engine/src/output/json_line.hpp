// Builds one JSON object as text, field by field, without a DOM: the run's
// log lines are written on the hot path. Numbers are written in the
// shortest form that reads back to the same double (non-finite ones as
// null, which JSON lacks a spelling for).
#pragma once

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>

#include "arcmas/toolkit/dumped_json.hpp"

namespace arcmas {

class JsonLine {
 public:
  /** Start a new line, keeping the memory of the last (a writer that logs
   *  often reuses one JsonLine and allocates only while lines grow). */
  JsonLine& reset() {
    text_.assign(1, '{');
    first_ = true;
    closed_ = false;
    return *this;
  }
  JsonLine& number(std::string_view key, double v) {
    this->key(key);
    append_number(v);
    return *this;
  }
  JsonLine& boolean(std::string_view key, bool v) {
    this->key(key);
    text_ += v ? "true" : "false";
    return *this;
  }
  JsonLine& string(std::string_view key, std::string_view v) {
    this->key(key);
    append_string(v);
    return *this;
  }
  JsonLine& null(std::string_view key) {
    this->key(key);
    text_ += "null";
    return *this;
  }
  /** A value that is already JSON text (e.g. a plugin's record object). */
  JsonLine& raw(std::string_view key, std::string_view json) {
    this->key(key);
    text_ += json;
    return *this;
  }
  /** Open a nested object under @p key; close it with end_object(). */
  JsonLine& begin_object(std::string_view key) {
    this->key(key);
    text_ += '{';
    first_ = true;
    return *this;
  }
  JsonLine& end_object() {
    text_ += '}';
    first_ = false;
    return *this;
  }
  /** The bytes written so far (the line is not closed). */
  std::size_t size() const { return text_.size(); }
  /** Room for a line of @p bytes, so that it grows without copies. */
  void reserve(std::size_t bytes) { text_.reserve(bytes); }
  /** The finished line, moved out (the JsonLine is done with). */
  std::string take() && {
    str();
    return std::move(text_);
  }
  /** The finished line. */
  const std::string& str() {
    if (!closed_) {
      text_ += '}';
      closed_ = true;
    }
    return text_;
  }

 private:
  void key(std::string_view k) {
    if (!first_) text_ += ',';
    first_ = false;
    append_string(k);
    text_ += ':';
  }
  void append_number(double v) {
    if (!std::isfinite(v)) {
      text_ += "null";
      return;
    }
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    text_.append(buf, static_cast<std::size_t>(r.ptr - buf));
  }
  // Invalid UTF-8 (a backend may answer anything) becomes U+FFFD, so every
  // line stays valid JSON.
  static std::size_t utf8_length(std::string_view s, std::size_t i) {
    const auto b = static_cast<unsigned char>(s[i]);
    std::size_t n = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2
                               : (b >> 4) == 0xE   ? 3
                               : (b >> 3) == 0x1E  ? 4
                                                   : 0;
    if (n == 0 || i + n > s.size()) return 0;
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return 0;
    return n;
  }
  void append_string(std::string_view s) {
    text_ += '"';
    for (std::size_t i = 0; i < s.size(); ++i) {
      // A run of plain ASCII in one piece.
      const std::size_t plain = static_cast<std::size_t>(sdk::end_of_plain_ascii(s.data() + i, s.data() + s.size()) -
                                                         (s.data() + i));
      if (plain > 0) {
        text_.append(s.data() + i, plain);
        i += plain;
        if (i == s.size()) break;
      }
      const char c = s[i];
      if (static_cast<unsigned char>(c) >= 0x80) {
        const std::size_t n = utf8_length(s, i);
        if (n == 0) {
          text_ += "\xEF\xBF\xBD";
        } else {
          text_.append(s.substr(i, n));
          i += n - 1;
        }
        continue;
      }
      switch (c) {
        case '"': text_ += "\\\""; break;
        case '\\': text_ += "\\\\"; break;
        case '\n': text_ += "\\n"; break;
        case '\r': text_ += "\\r"; break;
        case '\t': text_ += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) {
            static const char* hex = "0123456789abcdef";
            text_ += "\\u00";
            text_ += hex[(c >> 4) & 0xF];
            text_ += hex[c & 0xF];
          } else {
            text_ += c;
          }
      }
    }
    text_ += '"';
  }

  std::string text_{"{"};
  bool first_{true};
  bool closed_{false};
};

}  // namespace arcmas
