/**
 * @file llm_reason.hpp
 * @brief Why an LLM call fell through: the reasons (each counted on its
 *        own), their codes in the ABI (::arcmas_llm_reason), and the reading
 *        of an error text for a peer built before the codes existed.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "arcmas/abi.h"

namespace arcmas::sdk::llm {

/** Why an answer fell through, in the order the counters are reported. */
enum Reason : std::size_t { kTransport,
                            kTimeout,
                            kHttpStatus,
                            kMalformedJson,
                            kSchema,
                            kOutOfRange,
                            kTooLarge };
inline constexpr std::array<const char*, 7> kReasons = {"transport", "timeout", "http_status", "malformed_json",
                                                        "schema", "out_of_range", "too_large"};
static_assert(kTooLarge + 1 == kReasons.size());

// The ABI's codes are the reasons in the same order, after "none".
static_assert(ARCMAS_LLM_REASON_TRANSPORT == kTransport + 1 && ARCMAS_LLM_REASON_TIMEOUT == kTimeout + 1 &&
              ARCMAS_LLM_REASON_HTTP_STATUS == kHttpStatus + 1 &&
              ARCMAS_LLM_REASON_MALFORMED_JSON == kMalformedJson + 1 && ARCMAS_LLM_REASON_SCHEMA == kSchema + 1 &&
              ARCMAS_LLM_REASON_OUT_OF_RANGE == kOutOfRange + 1 && ARCMAS_LLM_REASON_TOO_LARGE == kTooLarge + 1);

/** The ABI code of @p reason. */
constexpr int32_t code_of(Reason reason) { return static_cast<int32_t>(reason) + 1; }

/** The reason an ABI code names; none for ARCMAS_LLM_REASON_NONE or a code
 *  this header does not know (a peer built against a newer one). */
constexpr std::optional<Reason> reason_of_code(int32_t code) {
  if (code < ARCMAS_LLM_REASON_TRANSPORT || code > ARCMAS_LLM_REASON_TOO_LARGE) return std::nullopt;
  return static_cast<Reason>(code - 1);
}

/** The reason named @p name ("timeout", ...), if it is one. */
inline std::optional<Reason> reason_named(const std::string& name) {
  for (std::size_t i = 0; i < kReasons.size(); ++i)
    if (name == kReasons[i]) return static_cast<Reason>(i);
  return std::nullopt;
}

inline bool mentions_timeout(const std::string& error) {
  std::string lower(error);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.find("timeout") != std::string::npos || lower.find("timed out") != std::string::npos;
}

/** The reason of a backend's error text: the fallback for a reply without
 *  a code (a peer built before the codes). The backends of this project
 *  begin it with the reason's name ("timeout: no answer from ..."); the
 *  text of any other backend is read as well as it can be, and a failure
 *  that names none of them is a transport failure. */
inline Reason classify_error(const std::string& error) {
  for (std::size_t i = 0; i < kReasons.size(); ++i) {
    const std::string prefix = std::string(kReasons[i]) + ":";
    if (error.rfind(prefix, 0) == 0) return static_cast<Reason>(i);
  }
  if (error.rfind("too_large", 0) == 0) return kTooLarge;
  if (error.rfind("HTTP ", 0) == 0) return kHttpStatus;
  if (mentions_timeout(error)) return kTimeout;
  return kTransport;
}

/** The reason of a failed reply: its code, or, without one, its text. */
inline Reason reason_of(int32_t code, const char* error) {
  if (auto r = reason_of_code(code)) return *r;
  return classify_error(error ? error : "");
}

/** A reply's reason, read from @p code (or @p error), of a failed reply. */
inline Reason reason_of(const arcmas_llm_reply2& reply) { return reason_of(reply.reason, reply.error); }

/** @p error as a peer that reads only the text must see it: unchanged if
 *  the text already reads as @p reason, else with the reason's name and a
 *  colon in front. */
inline std::string error_text_for(Reason reason, const std::string& error) {
  if (classify_error(error) == reason) return error;
  return std::string(kReasons[reason]) + (error.empty() ? "" : ": " + error);
}

}  // namespace arcmas::sdk::llm
