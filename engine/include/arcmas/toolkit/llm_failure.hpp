/**
 * @file llm_failure.hpp
 * @brief What every plugin that asks an LLM needs to read an answer and to
 *        name why one failed: the fall-through reasons (each counted on its
 *        own, in llm_reason.hpp), the answer text without
 *        a Markdown fence, and text made safe for a JSON log line.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "arcmas/llm_reason.hpp"

namespace arcmas::sdk::llm {

inline std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

/** The answer text without surrounding blanks and without a Markdown code
 *  fence (```json ... ``` or ``` ... ```) around it. */
inline std::string unfence(const std::string& text) {
  std::string s = trim(text);
  if (s.rfind("```", 0) != 0) return s;
  const auto eol = s.find('\n');
  if (eol == std::string::npos) return s;  // a single line: leave it to the parser
  s = s.substr(eol + 1);
  const auto close = s.rfind("```");
  if (close != std::string::npos) s = s.substr(0, close);
  return trim(s);
}

/** @p s with any invalid UTF-8 replaced, so that it can go into a JSON log line. */
inline std::string valid_utf8(const std::string& s) {
  if (s.empty()) return s;  // the usual case: nothing went wrong
  const std::string quoted = nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return nlohmann::json::parse(quoted).get<std::string>();
}

/** The length of @p s in UTF-8 characters. */
inline std::size_t utf8_length(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

/** At most @p n UTF-8 characters of @p s (a rationale cut to its limit). */
inline std::string first_chars(const std::string& s, std::size_t n) {
  std::size_t chars = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80 && chars++ == n) return s.substr(0, i);
  return s;
}

}  // namespace arcmas::sdk::llm
