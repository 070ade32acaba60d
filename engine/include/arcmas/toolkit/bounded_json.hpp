/**
 * @file bounded_json.hpp
 * @brief JSON parsed with limits on nesting, size and value count, for text
 *        that comes from outside the process: an LLM's answer, a manifest,
 *        a cassette line, a campaign file.
 *
 * nlohmann::json parses without recursion, but dump(), operator== and the
 * accessors a caller uses next recurse once per level: an answer of some
 * 70 000 nested arrays (140 KB) overflows the stack there. The limits are
 * therefore checked while parsing, from the parser's callback, which stops
 * the parse before a deep or huge tree is built.
 *
 * The depth bound, 512 levels, lies far above anything the project writes
 * (its schemas, manifests, cassettes and answers are at most a dozen levels
 * deep) and above the 256 levels a YAML document may have, so that a
 * manifest holding a resolved configuration can always be read back; and
 * far below the depth at which recursion over the tree could exhaust a
 * thread's stack.
 */
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace arcmas::sdk {

/** The deepest nesting of arrays and objects accepted ([] is one level). */
inline constexpr std::size_t kMaxJsonDepth = 512;
/** The largest text accepted, in bytes (the cap on every input file). */
inline constexpr std::size_t kMaxJsonBytes = std::size_t{64} << 20;
/** The most values (scalars, arrays and objects) accepted in one text. */
inline constexpr std::size_t kMaxJsonValues = std::size_t{1} << 22;

/** The bounds of one parse; the defaults suit every reader in the project. */
struct JsonLimits {
  std::size_t max_depth{kMaxJsonDepth};
  std::size_t max_bytes{kMaxJsonBytes};
  std::size_t max_values{kMaxJsonValues};
};

/** A text refused for its depth, size or value count (not for its syntax,
 *  which is nlohmann::json::parse_error). what() says which bound and,
 *  where known, at which byte; byte() is that offset from 0, or npos. */
class JsonLimitError : public std::runtime_error {
 public:
  JsonLimitError(const std::string& message, std::size_t byte) : std::runtime_error(message), byte_(byte) {}
  [[nodiscard]] std::size_t byte() const noexcept { return byte_; }

 private:
  std::size_t byte_;
};

namespace detail {

/** The offset of the bracket that opens level @p max_depth + 1 of @p text,
 *  or npos. Used only to say where a refused text went too deep: for a
 *  text valid up to that point this is exactly where the parser was. */
inline std::size_t json_depth_exceeded_at(std::string_view text, std::size_t max_depth) {
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) return i;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return std::string_view::npos;
}

struct JsonLimitReached {
  bool too_deep;
};

}  // namespace detail

/** @p text parsed as one JSON value within @p limits.
 *  @throws JsonLimitError past a limit (the parse stops there, with no deep
 *          tree built); nlohmann::json::parse_error on malformed JSON. */
inline nlohmann::json parse_bounded_json(std::string_view text, const JsonLimits& limits = {}) {
  if (text.size() > limits.max_bytes)
    throw JsonLimitError("more than " + std::to_string(limits.max_bytes) + " bytes (" + std::to_string(text.size()) +
                             "); expected a smaller JSON text",
                         limits.max_bytes);
  std::size_t values = 0;
  const auto watch = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    using E = nlohmann::json::parse_event_t;
    const bool opens = event == E::object_start || event == E::array_start;
    // depth counts the containers open around this one.
    if (opens && static_cast<std::size_t>(depth) + 1 > limits.max_depth) throw detail::JsonLimitReached{true};
    if ((opens || event == E::value) && ++values > limits.max_values) throw detail::JsonLimitReached{false};
    return true;
  };
  try {
    return nlohmann::json::parse(text.data(), text.data() + text.size(), watch);
  } catch (const detail::JsonLimitReached& r) {
    if (!r.too_deep)
      throw JsonLimitError("more than " + std::to_string(limits.max_values) + " values; expected a smaller JSON text",
                           std::string_view::npos);
    const std::size_t at = detail::json_depth_exceeded_at(text, limits.max_depth);
    throw JsonLimitError("nested deeper than " + std::to_string(limits.max_depth) + " levels" +
                             (at == std::string_view::npos ? std::string() : " at byte " + std::to_string(at)) +
                             "; expected a flatter JSON text",
                         at);
  }
}

/** @p text parsed as parse_bounded_json() does, a discarded value (see
 *  nlohmann::json::is_discarded()) for malformed JSON or one past a limit;
 *  @p why, if given, then says which. For readers that treat every bad
 *  text alike, as `json::parse(text, nullptr, false)` does. */
inline nlohmann::json parse_bounded_json_or_discarded(std::string_view text, std::string* why = nullptr,
                                                      const JsonLimits& limits = {}) {
  try {
    return parse_bounded_json(text, limits);
  } catch (const JsonLimitError& e) {
    if (why) *why = e.what();
  } catch (const nlohmann::json::exception& e) {
    if (why) *why = e.what();
  }
  return nlohmann::json(nlohmann::json::value_t::discarded);
}

}  // namespace arcmas::sdk
